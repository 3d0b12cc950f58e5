//! The two point types the pipeline passes between stages, in OpenCV's convention: pixel centres
//! at integer coordinates, `x` to the right, `y` down.

/// An integer image point (`cv::Point`): contour pixels and polygon vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Point {
    /// Column.
    pub x: i32,
    /// Row.
    pub y: i32,
}

impl Point {
    /// `Point { x, y }`.
    #[inline]
    pub const fn new(x: i32, y: i32) -> Self {
        Point { x, y }
    }
}

/// A single-precision image point (`cv::Point2f`): candidate and marker corners.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point2f {
    /// Column.
    pub x: f32,
    /// Row.
    pub y: f32,
}

impl Point2f {
    /// `Point2f { x, y }`.
    #[inline]
    pub const fn new(x: f32, y: f32) -> Self {
        Point2f { x, y }
    }
}

impl From<Point> for Point2f {
    /// OpenCV's `Point2f((float)p.x, (float)p.y)`.
    #[inline]
    fn from(p: Point) -> Self {
        Point2f::new(p.x as f32, p.y as f32)
    }
}
