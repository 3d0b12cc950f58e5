//! Camera files and EXIF intrinsics.
//!
//! Supported formats (auto-detected by [`parse_camera_file`]):
//! - OpenCV `FileStorage` YAML, as `cv::FileStorage` / `cv2.FileStorage` and OpenCV's calibration
//!   samples write it: the `%YAML:1.0` header (which generic YAML 1.2 parsers reject), `---`, and
//!   matrices as `!!opencv-matrix` nodes `{rows, cols, dt, data}` whose `data` sequence may span
//!   lines. Fields: `camera_matrix` (3×3), `distortion_coefficients` (4, 5 or 8 values as 1×N or
//!   N×1), and optionally `image_width`, `image_height`. Other fields are ignored.
//! - OpenCV `FileStorage` JSON: the same fields, matrices as
//!   `{"type_id": "opencv-matrix", "rows": .., "cols": .., "dt": .., "data": [..]}`.
//! - ROS `camera_info` YAML (`camera_calibration_parsers`): `image_width`, `image_height`,
//!   `camera_matrix: {rows, cols, data}`, `distortion_model` (`plumb_bob`, 5 coefficients, or
//!   `rational_polynomial`, 8), `distortion_coefficients: {rows, cols, data}`; and the
//!   `sensor_msgs/CameraInfo` message form with `K` / `D` (or ROS 2's `k` / `d`) as flat lists and
//!   `width` / `height`.
//!
//! The parsers take the file's text and a display name (usually the path) that every error
//! message starts with, followed by the field and what is wrong with it; they never touch the
//! file system. XML `FileStorage` files are recognised and rejected with a message.
//!
//! Without a camera file, [`intrinsics_from_exif`] estimates a distortion-free camera from an
//! image's EXIF tags.

use std::fmt;

use crate::Error;

use super::camera::{Camera, Distortion, IntrinsicsSource};

// ---------------------------------------------------------------------------------------------
// A small document tree shared by the YAML and JSON readers.

#[derive(Debug, Clone, PartialEq)]
enum Node {
    /// A scalar as written (quotes removed), with whether it was quoted.
    Scalar {
        text: String,
        quoted: bool,
    },
    Seq(Vec<Node>),
    /// Keys in file order, with an optional tag (`!!opencv-matrix`).
    Map {
        entries: Vec<(String, Node)>,
        tag: Option<String>,
    },
    Null,
}

impl Node {
    fn get(&self, key: &str) -> Option<&Node> {
        match self {
            Node::Map { entries, .. } => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Node::Scalar { .. } => "a scalar",
            Node::Seq(_) => "a sequence",
            Node::Map { .. } => "a mapping",
            Node::Null => "empty",
        }
    }
}

/// Where an error is: the file's display name and the field.
struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: &str, msg: impl fmt::Display) -> Error {
        if field.is_empty() {
            Error::Format(format!("{}: {msg}", self.file))
        } else {
            Error::Format(format!("{}: field `{field}`: {msg}", self.file))
        }
    }
}

/// A YAML / OpenCV number: `1000.`, `-2.5e-3`, `.Inf`, `-.inf`, `.NaN`, integers.
fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    match t.to_ascii_lowercase().as_str() {
        ".inf" | "+.inf" => return Some(f64::INFINITY),
        "-.inf" => return Some(f64::NEG_INFINITY),
        ".nan" => return Some(f64::NAN),
        _ => {}
    }
    // Rust's parser also accepts "inf", "nan", "infinity": not numbers in YAML or JSON.
    if !t
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
    {
        return None;
    }
    t.parse::<f64>().ok()
}

fn number(ctx: &Ctx, field: &str, node: &Node) -> Result<f64, Error> {
    match node {
        Node::Scalar {
            text,
            quoted: false,
        } => parse_number(text).ok_or_else(|| ctx.err(field, format!("`{text}` is not a number"))),
        Node::Scalar { text, quoted: true } => {
            Err(ctx.err(field, format!("\"{text}\" is a string, not a number")))
        }
        other => Err(ctx.err(field, format!("expected a number, found {}", other.kind()))),
    }
}

fn integer(ctx: &Ctx, field: &str, node: &Node) -> Result<u32, Error> {
    let v = number(ctx, field, node)?;
    if v.fract() != 0.0 || !(0.0..=f64::from(u32::MAX)).contains(&v) {
        return Err(ctx.err(field, format!("{v} is not a non-negative integer")));
    }
    Ok(v as u32)
}

/// A matrix field: an `opencv-matrix` / ROS `{rows, cols, data}` mapping, or a flat list (the
/// ROS message form). Returns (rows, cols, values).
fn matrix(ctx: &Ctx, field: &str, node: &Node) -> Result<(usize, usize, Vec<f64>), Error> {
    let values = |data: &Node, what: &str| -> Result<Vec<f64>, Error> {
        match data {
            Node::Seq(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| number(ctx, &format!("{field}.{what}[{i}]"), v))
                .collect(),
            Node::Null => Ok(Vec::new()),
            other => Err(ctx.err(
                &format!("{field}.{what}"),
                format!("expected a sequence of numbers, found {}", other.kind()),
            )),
        }
    };
    match node {
        Node::Seq(_) => {
            let v = values(node, "")?;
            Ok((1, v.len(), v))
        }
        Node::Map { tag, .. } => {
            if let Some(t) = tag {
                let t = t.trim_start_matches('!');
                if t != "opencv-matrix" {
                    return Err(ctx.err(field, format!("unsupported type `{t}`")));
                }
            }
            if let Some(Node::Scalar { text, .. }) = node.get("type_id") {
                if text != "opencv-matrix" {
                    return Err(ctx.err(field, format!("unsupported type_id `{text}`")));
                }
            }
            let get = |k: &str| {
                node.get(k)
                    .ok_or_else(|| ctx.err(field, format!("missing `{k}`")))
            };
            let rows = integer(ctx, &format!("{field}.rows"), get("rows")?)? as usize;
            let cols = integer(ctx, &format!("{field}.cols"), get("cols")?)? as usize;
            let mut single = false;
            if let Some(dt) = node.get("dt") {
                match dt {
                    Node::Scalar { text, .. }
                        if matches!(text.as_str(), "d" | "f" | "i" | "u" | "s" | "w" | "c") =>
                    {
                        single = text == "f";
                    }
                    Node::Scalar { text, .. } => {
                        return Err(ctx.err(
                            &format!("{field}.dt"),
                            format!("`{text}` is not a single-channel element type"),
                        ));
                    }
                    other => {
                        return Err(
                            ctx.err(&format!("{field}.dt"), format!("found {}", other.kind()))
                        );
                    }
                }
            }
            let mut v = values(get("data")?, "data")?;
            if single {
                // A `float` matrix: OpenCV reads the decimal into a float (then converts it to
                // double where it uses it); the file has only float precision.
                for x in &mut v {
                    *x = f64::from(*x as f32);
                }
            }
            if v.len() != rows * cols {
                return Err(ctx.err(
                    &format!("{field}.data"),
                    format!(
                        "{} values but rows × cols = {rows} × {cols} = {}",
                        v.len(),
                        rows * cols
                    ),
                ));
            }
            Ok((rows, cols, v))
        }
        other => Err(ctx.err(field, format!("expected a matrix, found {}", other.kind()))),
    }
}

fn build_camera(ctx: &Ctx, root: &Node) -> Result<Camera, Error> {
    if !matches!(root, Node::Map { .. }) {
        return Err(ctx.err(
            "",
            format!("expected a mapping at the top level, found {}", root.kind()),
        ));
    }
    let keys = || match root {
        Node::Map { entries, .. } => entries
            .iter()
            .map(|(k, _)| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", "),
        _ => String::new(),
    };
    // Camera matrix: camera_matrix (OpenCV, ROS) or K / k (CameraInfo message).
    let (kname, knode) = ["camera_matrix", "K", "k"]
        .iter()
        .find_map(|k| root.get(k).map(|n| (*k, n)))
        .ok_or_else(|| {
            ctx.err(
                "camera_matrix",
                format!("missing (the file has {})", keys()),
            )
        })?;
    let (rows, cols, k) = matrix(ctx, kname, knode)?;
    let flat = matches!(knode, Node::Seq(_));
    if (flat && k.len() != 9) || (!flat && (rows, cols) != (3, 3)) {
        return Err(ctx.err(
            kname,
            if flat {
                format!("expected 9 values (3×3), found {}", k.len())
            } else {
                format!("expected a 3×3 matrix, found {rows}×{cols}")
            },
        ));
    }
    let km = [[k[0], k[1], k[2]], [k[3], k[4], k[5]], [k[6], k[7], k[8]]];
    let camera = Camera::from_matrix(&km).map_err(|e| ctx.err(kname, strip_kind(&e)))?;

    // Distortion.
    let (dname, dnode) = ["distortion_coefficients", "D", "d"]
        .iter()
        .find_map(|k| root.get(k).map(|n| (*k, n)))
        .ok_or_else(|| {
            ctx.err(
                "distortion_coefficients",
                format!(
                    "missing (the file has {}; write 4 or 5 zeros for a camera without distortion)",
                    keys()
                ),
            )
        })?;
    let (rows, cols, d) = matrix(ctx, dname, dnode)?;
    if !d.is_empty() && rows != 1 && cols != 1 {
        return Err(ctx.err(dname, format!("expected 1×N or N×1, found {rows}×{cols}")));
    }
    if let Some(model) = root.get("distortion_model") {
        let Node::Scalar { text: model, .. } = model else {
            return Err(ctx.err(
                "distortion_model",
                format!("expected a name, found {}", model.kind()),
            ));
        };
        let ok = match model.as_str() {
            "plumb_bob" => d.is_empty() || d.len() == 4 || d.len() == 5,
            "rational_polynomial" => d.is_empty() || d.len() == 8,
            "equidistant" | "fisheye" | "kannala_brandt" => {
                return Err(ctx.err(
                    "distortion_model",
                    format!("`{model}` (fisheye) is not supported; only plumb_bob and rational_polynomial"),
                ));
            }
            other => {
                return Err(ctx.err(
                    "distortion_model",
                    format!("unknown model `{other}`; expected plumb_bob or rational_polynomial"),
                ));
            }
        };
        if !ok {
            return Err(ctx.err(
                dname,
                format!(
                    "{} coefficients do not fit distortion_model `{model}`",
                    d.len()
                ),
            ));
        }
    }
    let dist = Distortion::new(&d).map_err(|e| ctx.err(dname, strip_kind(&e)))?;
    let mut camera = camera
        .with_distortion(dist)
        .with_source(IntrinsicsSource::File(ctx.file.to_string()));

    // Image size.
    let size_field =
        |names: &[&'static str]| names.iter().find_map(|k| root.get(k).map(|n| (*k, n)));
    let w = size_field(&["image_width", "width"]);
    let h = size_field(&["image_height", "height"]);
    match (w, h) {
        (Some((wn, w)), Some((hn, h))) => {
            let w = integer(ctx, wn, w)?;
            let h = integer(ctx, hn, h)?;
            if w == 0 || h == 0 {
                return Err(ctx.err(if w == 0 { wn } else { hn }, "must be positive"));
            }
            camera = camera.with_image_size(w, h);
        }
        (Some((wn, _)), None) => {
            return Err(ctx.err("image_height", format!("missing (`{wn}` is given)")));
        }
        (None, Some((hn, _))) => {
            return Err(ctx.err("image_width", format!("missing (`{hn}` is given)")));
        }
        (None, None) => {}
    }
    Ok(camera)
}

fn strip_kind(e: &Error) -> String {
    match e {
        Error::InvalidArgument(m) | Error::Decode(m) | Error::Format(m) => m.clone(),
    }
}

/// Parses any supported camera file: JSON when the text starts with `{`, otherwise YAML
/// (OpenCV `FileStorage` or ROS `camera_info`). `name` is used in error messages.
pub fn parse_camera_file(text: &str, name: &str) -> Result<Camera, Error> {
    let t = text.trim_start_matches('\u{feff}').trim_start();
    if t.starts_with('{') {
        parse_opencv_json(text, name)
    } else if t.starts_with("<?xml") || t.starts_with("<opencv_storage") {
        Err(Error::Format(format!(
            "{name}: XML FileStorage files are not supported; write YAML or JSON (e.g. \
             cv2.FileStorage(\"camera.yml\", cv2.FILE_STORAGE_WRITE))"
        )))
    } else {
        parse_yaml_camera(text, name)
    }
}

/// Parses an OpenCV `FileStorage` YAML file or a ROS `camera_info` YAML file.
pub fn parse_yaml_camera(text: &str, name: &str) -> Result<Camera, Error> {
    let ctx = Ctx { file: name };
    let root =
        yaml::parse(text).map_err(|(line, msg)| ctx.err("", format!("line {line}: {msg}")))?;
    build_camera(&ctx, &root)
}

/// Parses an OpenCV `FileStorage` JSON file.
pub fn parse_opencv_json(text: &str, name: &str) -> Result<Camera, Error> {
    let ctx = Ctx { file: name };
    let value: serde_json::Value = serde_json::from_str(text.trim_start_matches('\u{feff}'))
        .map_err(|e| ctx.err("", format!("invalid JSON: {e}")))?;
    build_camera(&ctx, &from_json(&value))
}

fn from_json(v: &serde_json::Value) -> Node {
    use serde_json::Value;
    match v {
        Value::Null => Node::Null,
        Value::Bool(b) => Node::Scalar {
            text: b.to_string(),
            quoted: false,
        },
        Value::Number(n) => Node::Scalar {
            text: n.to_string(),
            quoted: false,
        },
        Value::String(s) => Node::Scalar {
            text: s.clone(),
            quoted: true,
        },
        Value::Array(a) => Node::Seq(a.iter().map(from_json).collect()),
        Value::Object(o) => Node::Map {
            entries: o.iter().map(|(k, v)| (k.clone(), from_json(v))).collect(),
            tag: None,
        },
    }
}

/// The subset of YAML that camera files use: block mappings and sequences by indentation, flow
/// sequences / mappings (which may span lines), plain and quoted scalars, comments, tags, and
/// OpenCV's `%YAML:1.0` directive.
mod yaml {
    use super::Node;

    type PResult<T> = Result<T, (usize, String)>;

    struct Line<'a> {
        no: usize,
        indent: usize,
        text: &'a str,
    }

    /// Strips a comment (`#` at the start or after whitespace, outside quotes).
    fn strip_comment(s: &str) -> &str {
        let b = s.as_bytes();
        let (mut sq, mut dq) = (false, false);
        for i in 0..b.len() {
            match b[i] {
                b'\'' if !dq => sq = !sq,
                b'"' if !sq && (i == 0 || b[i - 1] != b'\\') => dq = !dq,
                b'#' if !sq && !dq && (i == 0 || b[i - 1] == b' ' || b[i - 1] == b'\t') => {
                    return &s[..i];
                }
                _ => {}
            }
        }
        s
    }

    pub(super) fn parse(text: &str) -> PResult<Node> {
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let raw = raw.trim_start_matches('\u{feff}');
            let body = strip_comment(raw).trim_end();
            let trimmed = body.trim_start();
            if trimmed.is_empty() {
                continue;
            }
            if raw.starts_with('%') || trimmed == "---" || trimmed == "..." {
                continue;
            }
            if body.starts_with('\t') {
                return Err((i + 1, "tab used for indentation".into()));
            }
            let indent = body.len() - trimmed.len();
            let text = trimmed.strip_prefix("--- ").unwrap_or(trimmed);
            lines.push(Line {
                no: i + 1,
                indent,
                text,
            });
        }
        if lines.is_empty() {
            return Err((1, "the file is empty".into()));
        }
        let mut p = Parser {
            lines,
            idx: 0,
            depth: 0,
        };
        let indent = p.lines[0].indent;
        let root = p.block(indent)?;
        if p.idx < p.lines.len() {
            let l = &p.lines[p.idx];
            return Err((l.no, format!("unexpected `{}` (bad indentation?)", l.text)));
        }
        Ok(root)
    }

    struct Parser<'a> {
        lines: Vec<Line<'a>>,
        idx: usize,
        depth: usize,
    }

    fn is_seq_item(t: &str) -> bool {
        t == "-" || t.starts_with("- ")
    }

    /// Splits `key: value` at the first `:` followed by a space or the end, outside quotes and
    /// flow brackets. Returns None for a line that is not a mapping entry.
    fn split_key(t: &str) -> Option<(String, &str)> {
        let b = t.as_bytes();
        if b.first().is_some_and(|c| matches!(c, b'[' | b'{')) {
            return None;
        }
        if let Some(q @ (b'"' | b'\'')) = b.first().copied() {
            let end = t[1..].find(q as char)? + 1;
            let rest = t[end + 1..].trim_start();
            let rest = rest.strip_prefix(':')?;
            return Some((t[1..end].to_string(), rest.trim_start()));
        }
        for i in 0..b.len() {
            if b[i] == b':' && (i + 1 == b.len() || b[i + 1] == b' ') {
                return Some((t[..i].trim_end().to_string(), t[i + 1..].trim_start()));
            }
        }
        None
    }

    impl<'a> Parser<'a> {
        fn block(&mut self, indent: usize) -> PResult<Node> {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return Err((self.lines[self.idx].no, "nested too deeply".into()));
            }
            let r = self.block_inner(indent);
            self.depth -= 1;
            r
        }

        fn block_inner(&mut self, indent: usize) -> PResult<Node> {
            let l = &self.lines[self.idx];
            if is_seq_item(l.text) {
                self.sequence(indent)
            } else {
                self.mapping(indent)
            }
        }

        fn mapping(&mut self, indent: usize) -> PResult<Node> {
            let mut entries: Vec<(String, Node)> = Vec::new();
            while self.idx < self.lines.len() {
                let (no, ind, text) = {
                    let l = &self.lines[self.idx];
                    (l.no, l.indent, l.text)
                };
                if ind < indent {
                    break;
                }
                if ind > indent {
                    return Err((no, format!("unexpected indentation at `{text}`")));
                }
                if is_seq_item(text) {
                    break;
                }
                let (key, rest) = split_key(text)
                    .ok_or((no, format!("expected `key: value`, found `{text}`")))?;
                if entries.iter().any(|(k, _)| *k == key) {
                    return Err((no, format!("duplicate key `{key}`")));
                }
                self.idx += 1;
                let value = self.value(no, indent, rest, true)?;
                entries.push((key, value));
            }
            Ok(Node::Map { entries, tag: None })
        }

        fn sequence(&mut self, indent: usize) -> PResult<Node> {
            let mut items = Vec::new();
            while self.idx < self.lines.len() {
                let (no, ind, text) = {
                    let l = &self.lines[self.idx];
                    (l.no, l.indent, l.text)
                };
                if ind != indent || !is_seq_item(text) {
                    if ind > indent {
                        return Err((no, format!("unexpected indentation at `{text}`")));
                    }
                    break;
                }
                let rest = text[1..].trim_start();
                if !rest.is_empty() && split_key(rest).is_some() {
                    // `- key: value`: a mapping whose first entry is on this line.
                    let offset = text.len() - rest.len();
                    self.lines[self.idx].indent = indent + offset;
                    self.lines[self.idx].text = rest;
                    items.push(self.mapping(indent + offset)?);
                } else {
                    self.idx += 1;
                    items.push(self.value(no, indent, rest, false)?);
                }
            }
            Ok(Node::Seq(items))
        }

        /// The value after `key:` (or `-`) on line `no` of a node at `indent`.
        fn value(
            &mut self,
            no: usize,
            indent: usize,
            rest: &'a str,
            in_map: bool,
        ) -> PResult<Node> {
            let mut rest = rest;
            let mut tag = None;
            if rest.starts_with('!') {
                let end = rest.find(' ').unwrap_or(rest.len());
                tag = Some(rest[..end].trim_start_matches('!').to_string());
                rest = rest[end..].trim_start();
            }
            let node = if rest.is_empty() {
                match self.lines.get(self.idx) {
                    Some(next) if next.indent > indent => {
                        let ni = next.indent;
                        self.block(ni)?
                    }
                    // A sequence may sit at the same indentation as its key.
                    Some(next) if in_map && next.indent == indent && is_seq_item(next.text) => {
                        self.sequence(indent)?
                    }
                    _ => Node::Null,
                }
            } else if rest.starts_with('[') || rest.starts_with('{') {
                // Gather continuation lines until the brackets balance.
                let mut buf = rest.to_string();
                while !balanced(&buf)? {
                    let Some(next) = self.lines.get(self.idx) else {
                        return Err((no, "unterminated `[` or `{`".into()));
                    };
                    buf.push(' ');
                    buf.push_str(next.text);
                    self.idx += 1;
                }
                let mut f = Flow {
                    s: buf.as_bytes(),
                    i: 0,
                    line: no,
                    depth: 0,
                };
                let v = f.value()?;
                f.ws();
                if f.i != f.s.len() {
                    return Err((no, format!("unexpected text after `{}`", &buf[..f.i])));
                }
                v
            } else {
                scalar(rest).map_err(|m| (no, m))?
            };
            Ok(match (tag, node) {
                (Some(t), Node::Map { entries, .. }) => Node::Map {
                    entries,
                    tag: Some(t),
                },
                (_, n) => n,
            })
        }
    }

    fn balanced(s: &str) -> PResult<bool> {
        let mut depth = 0i32;
        let (mut sq, mut dq) = (false, false);
        let b = s.as_bytes();
        for i in 0..b.len() {
            match b[i] {
                b'\'' if !dq => sq = !sq,
                b'"' if !sq && (i == 0 || b[i - 1] != b'\\') => dq = !dq,
                b'[' | b'{' if !sq && !dq => depth += 1,
                b']' | b'}' if !sq && !dq => depth -= 1,
                _ => {}
            }
        }
        Ok(depth <= 0)
    }

    fn scalar(s: &str) -> Result<Node, String> {
        let s = s.trim();
        if let Some(inner) = s.strip_prefix('"') {
            let inner = inner
                .strip_suffix('"')
                .ok_or(format!("unterminated string `{s}`"))?;
            return Ok(Node::Scalar {
                text: unescape(inner),
                quoted: true,
            });
        }
        if let Some(inner) = s.strip_prefix('\'') {
            let inner = inner
                .strip_suffix('\'')
                .ok_or(format!("unterminated string `{s}`"))?;
            return Ok(Node::Scalar {
                text: inner.replace("''", "'"),
                quoted: true,
            });
        }
        if s == "~" || s == "null" {
            return Ok(Node::Null);
        }
        Ok(Node::Scalar {
            text: s.to_string(),
            quoted: false,
        })
    }

    fn unescape(s: &str) -> String {
        let mut out = String::with_capacity(s.len());
        let mut it = s.chars();
        while let Some(c) = it.next() {
            if c == '\\' {
                match it.next() {
                    Some('n') => out.push('\n'),
                    Some('t') => out.push('\t'),
                    Some(o) => out.push(o),
                    None => {}
                }
            } else {
                out.push(c);
            }
        }
        out
    }

    /// Nesting deeper than this is rejected (camera files nest 2 levels; this bounds the
    /// recursion on hostile input).
    const MAX_DEPTH: usize = 64;

    struct Flow<'b> {
        s: &'b [u8],
        i: usize,
        line: usize,
        depth: usize,
    }

    impl Flow<'_> {
        fn ws(&mut self) {
            while self.i < self.s.len() && (self.s[self.i] as char).is_ascii_whitespace() {
                self.i += 1;
            }
        }

        fn err<T>(&self, msg: impl Into<String>) -> PResult<T> {
            Err((self.line, msg.into()))
        }

        fn value(&mut self) -> PResult<Node> {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return self.err("nested too deeply");
            }
            let v = self.value_inner();
            self.depth -= 1;
            v
        }

        fn value_inner(&mut self) -> PResult<Node> {
            self.ws();
            match self.s.get(self.i) {
                Some(b'[') => {
                    self.i += 1;
                    let mut items = Vec::new();
                    loop {
                        self.ws();
                        if self.s.get(self.i) == Some(&b']') {
                            self.i += 1;
                            return Ok(Node::Seq(items));
                        }
                        items.push(self.value()?);
                        self.ws();
                        match self.s.get(self.i) {
                            Some(b',') => self.i += 1,
                            Some(b']') => {}
                            _ => return self.err("expected `,` or `]` in a flow sequence"),
                        }
                    }
                }
                Some(b'{') => {
                    self.i += 1;
                    let mut entries = Vec::new();
                    loop {
                        self.ws();
                        if self.s.get(self.i) == Some(&b'}') {
                            self.i += 1;
                            return Ok(Node::Map { entries, tag: None });
                        }
                        let key = match self.value()? {
                            Node::Scalar { text, .. } => text,
                            _ => return self.err("a flow mapping key must be a scalar"),
                        };
                        self.ws();
                        if self.s.get(self.i) != Some(&b':') {
                            return self.err(format!("expected `:` after `{key}`"));
                        }
                        self.i += 1;
                        let v = self.value()?;
                        entries.push((key, v));
                        self.ws();
                        match self.s.get(self.i) {
                            Some(b',') => self.i += 1,
                            Some(b'}') => {}
                            _ => return self.err("expected `,` or `}` in a flow mapping"),
                        }
                    }
                }
                Some(q @ (b'"' | b'\'')) => {
                    let q = *q;
                    let start = self.i;
                    self.i += 1;
                    while self.i < self.s.len()
                        && !(self.s[self.i] == q && self.s[self.i - 1] != b'\\')
                    {
                        self.i += 1;
                    }
                    if self.i >= self.s.len() {
                        return self.err("unterminated string");
                    }
                    self.i += 1;
                    let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                    scalar(&text).map_err(|m| (self.line, m))
                }
                Some(_) => {
                    let start = self.i;
                    while self.i < self.s.len() {
                        let c = self.s[self.i];
                        if matches!(c, b',' | b']' | b'}')
                            || (c == b':'
                                && self
                                    .s
                                    .get(self.i + 1)
                                    .is_none_or(|n| n.is_ascii_whitespace()))
                        {
                            break;
                        }
                        self.i += 1;
                    }
                    let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                    if text.trim().is_empty() {
                        return self.err("empty value in a flow collection");
                    }
                    scalar(&text).map_err(|m| (self.line, m))
                }
                None => self.err("unexpected end of a flow collection"),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// EXIF

/// The outcome of [`intrinsics_from_exif`].
#[derive(Debug, Clone, PartialEq)]
pub enum ExifIntrinsics {
    /// A distortion-free camera estimated from EXIF; its [`Camera::source`] is
    /// [`IntrinsicsSource::Exif`] with a description of the tags used.
    Estimated(Camera),
    /// The image carries no usable focal length: pose cannot be computed without a camera file.
    /// The text says what was missing.
    Unavailable(String),
}

/// Estimates intrinsics for an image of `width × height` pixels from the EXIF tags in its file
/// `bytes` (JPEG, TIFF, PNG, HEIF or WebP; `kamadak-exif`). The principal point is the image
/// centre, `((w − 1)/2, (h − 1)/2)` in OpenCV's pixel-centre coordinates, there is no
/// distortion, and `fx = fy` unless the focal-plane resolutions differ. In order of preference:
///
/// 1. `FocalLength` `F` (mm) with `FocalPlaneXResolution` `Rx` (pixels per
///    `FocalPlaneResolutionUnit`: 2 = inch = 25.4 mm (the default), 3 = cm, 4 = mm, 5 = µm):
///    `fx = F · Rx / unit_mm`, and `fy` likewise from `FocalPlaneYResolution` (`fx` if absent).
///    The resolution refers to the image as the camera wrote it (`PixelXDimension` ×
///    `PixelYDimension`); a resized image scales `fx`, `fy` by `width / PixelXDimension` and
///    `height / PixelYDimension`. This is exact when the tags are right, so it goes first.
/// 2. `FocalLengthIn35mmFilm` `f35` (mm): the focal length that gives a 36 × 24 mm frame the
///    same angle of view. Camera makers match the **diagonal** (the "crop factor" is the ratio of
///    diagonals, `√(36² + 24²) = 43.27 mm`), so for an image of diagonal `d = √(w² + h²)` pixels
///    `fx = fy = f35 · d / 43.27`. For a 3:2 image this is `f35 · max(w, h) / 36`; for 4:3 it is
///    4% more than matching the long side to 36 mm would give. `f35` is a whole number of mm, so
///    expect about ±2% at phone focal lengths (26 mm), plus the maker's own rounding.
///
/// Errors only for a zero-sized image; a file without EXIF, or EXIF without these tags, gives
/// [`ExifIntrinsics::Unavailable`].
pub fn intrinsics_from_exif(
    bytes: &[u8],
    width: u32,
    height: u32,
    name: &str,
) -> Result<ExifIntrinsics, Error> {
    use exif::{In, Tag, Value};
    if width == 0 || height == 0 {
        return Err(Error::InvalidArgument(format!(
            "{name}: image size {width}×{height}"
        )));
    }
    let exif = match exif::Reader::new().read_from_container(&mut std::io::Cursor::new(bytes)) {
        Ok(e) => e,
        Err(e) => {
            return Ok(ExifIntrinsics::Unavailable(format!(
                "{name}: no camera file and no EXIF data ({e}); pose needs the camera intrinsics"
            )));
        }
    };
    let rational = |tag: Tag| -> Option<f64> {
        let f = exif.get_field(tag, In::PRIMARY)?;
        let v = match &f.value {
            Value::Rational(v) => v.first().map(|r| r.to_f64()),
            Value::SRational(v) => v.first().map(|r| r.to_f64()),
            other => other.get_uint(0).map(f64::from),
        }?;
        (v.is_finite() && v > 0.0).then_some(v)
    };
    let uint = |tag: Tag| {
        exif.get_field(tag, In::PRIMARY)
            .and_then(|f| f.value.get_uint(0))
    };
    let (w, h) = (f64::from(width), f64::from(height));
    let (cx, cy) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);

    let focal = rational(Tag::FocalLength);
    let xres = rational(Tag::FocalPlaneXResolution);
    if let (Some(f_mm), Some(xres)) = (focal, xres) {
        let unit = uint(Tag::FocalPlaneResolutionUnit).unwrap_or(2);
        let unit_mm = match unit {
            2 => Some(25.4),
            3 => Some(10.0),
            4 => Some(1.0),
            5 => Some(0.001),
            _ => None,
        };
        if let Some(unit_mm) = unit_mm {
            let yres = rational(Tag::FocalPlaneYResolution).unwrap_or(xres);
            let sx = uint(Tag::PixelXDimension)
                .filter(|&v| v > 0)
                .map_or(1.0, |v| w / f64::from(v));
            let sy = uint(Tag::PixelYDimension)
                .filter(|&v| v > 0)
                .map_or(sx, |v| h / f64::from(v));
            let fx = f_mm * xres / unit_mm * sx;
            let fy = f_mm * yres / unit_mm * sy;
            let camera = Camera::new(fx, fy, cx, cy)?
                .with_image_size(width, height)
                .with_source(IntrinsicsSource::Exif(format!(
                    "EXIF FocalLength {f_mm} mm × FocalPlaneXResolution {xres} px per {unit_mm} mm"
                )));
            return Ok(ExifIntrinsics::Estimated(camera));
        }
    }
    if let Some(f35) = uint(Tag::FocalLengthIn35mmFilm).filter(|&v| v > 0) {
        let diag_35 = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
        let f = f64::from(f35) * (w * w + h * h).sqrt() / diag_35;
        let camera = Camera::new(f, f, cx, cy)?
            .with_image_size(width, height)
            .with_source(IntrinsicsSource::Exif(format!(
                "EXIF FocalLengthIn35mmFilm {f35} mm (diagonal of 43.27 mm)"
            )));
        return Ok(ExifIntrinsics::Estimated(camera));
    }
    Ok(ExifIntrinsics::Unavailable(format!(
        "{name}: no camera file, and the EXIF data has neither FocalLengthIn35mmFilm nor FocalLength \
         with FocalPlaneXResolution; pose needs the camera intrinsics"
    )))
}
