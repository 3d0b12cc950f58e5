//! `seamark generate`: the markers seamark detects, made from the same dictionaries (the
//! library's `generate` module does the work; this writes the files).

use super::CliError;
use super::atomic::write_atomic_bytes;
use clap::{Args as ClapArgs, Subcommand};
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, GrayImage, ImageEncoder};
use seamark::PredefinedDictionary;
use seamark::generate::mesh::{
    THREEMF_CONTENT_TYPES, THREEMF_RELS, check_solid, stl_ascii, stl_binary, threemf_model,
};
use seamark::generate::preview::{View, render};
use seamark::generate::{
    BackPattern, EnclosureShape, EnclosureSpec, GridBoard, Paper, SheetSpec, SvgSide, board_image,
    board_image_with_ids, board_rig_json, board_rig_json_with_ids, board_size_at_scale, board_svg,
    board_svg_with_ids, describe_ids, enclosure, marker_image, marker_svg, page_svg, pages_pdf,
    parse_ids, sheet,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// One marker as an image (PNG or PGM, the pixels of OpenCV's
    /// `cv2.aruco.generateImageMarker`) or as SVG (exact vector cells):
    /// seamark generate marker --dict NAME --id N --size PX [--border-bits B] [--invert] OUT.
    Marker(MarkerArgs),
    /// A grid board (PNG with the pixels of OpenCV's `GridBoard.generateImage`, or SVG at true
    /// size) and its rig file for `seamark detect --rig`:
    /// seamark generate board --dict NAME --markers-x X --markers-y Y --marker-length M
    /// --separation S [--first-id K | --ids LIST] [--px-per-metre P | --size WxH] OUT --rig RIG.json.
    Board(BoardArgs),
    /// Markers to print at true size, with id and dictionary under each and cut marks, on as
    /// many pages as needed (PDF, or one SVG per page):
    /// seamark generate sheet --dict NAME --ids 0-11,20 --marker-mm 100 [--paper a4|a3|letter]
    /// [--margin-mm M] OUT.pdf|OUT.svg.
    Sheet(SheetArgs),
    /// The 3D binary marker as meshes to print: the pattern plate (holes where the code is dark)
    /// and the dark enclosure that holds it, STL or 3MF (two objects, for two colours):
    /// seamark generate enclosure --dict NAME --id N [--shape square|circle|hexagon]
    /// [--pattern none|triangles] [...] OUT.stl|OUT.3mf.
    Enclosure(EnclosureArgs),
}

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
The defaults are the seed paper's 3D-BM: a 100 mm plate 1 mm thick, 100 mm in front of the
enclosure's back wall, 10 mm clear of its side walls, 3 mm walls. Millimetres throughout; x and y
as the marker is seen, z towards the viewer, the enclosure's outside bottom at z = 0.

The plate's material is the marker's black cells (border ring and 0-bits), so in front of the dark
enclosure the marker reads inverted: detect it with --inverted. Code cells cut off from the ring
(islands) are tied to it by ribs one seventh of a cell wide, and cells touching only at a corner
get a small corner fill; the command says how many. Four posts under the ring's corners carry the
plate. --pattern triangles adds triangular ridges (20 mm pitch, 10 mm high) inside the back wall;
--mount-holes four 4.5 mm square screw holes through it.

STL (binary, or --ascii) holds plate and enclosure as closed shells; 3MF holds them as two
objects (plate, enclosure) to print in two colours. --preview writes a shaded picture.

Examples:
  seamark generate enclosure --dict 4x4_50 --id 7 marker7.3mf --preview marker7.png
  seamark generate enclosure --dict 4x4_50 --id 7 --shape hexagon --pattern triangles m7.stl")]
struct EnclosureArgs {
    /// Dictionary (a name from `seamark dictionaries`: DICT_4X4_50 or 4x4_50).
    #[arg(long)]
    dict: String,
    /// Marker id in the dictionary.
    #[arg(long)]
    id: usize,
    /// Cross-section of the enclosure: square, circle or hexagon.
    #[arg(long, default_value = "square")]
    shape: String,
    /// Relief inside the back wall: none or triangles.
    #[arg(long, default_value = "none")]
    pattern: String,
    /// Side of the pattern plate (the marker, border included), mm.
    #[arg(long, default_value_t = 100.0, value_name = "MM")]
    pattern_side_mm: f64,
    /// Plate thickness, mm.
    #[arg(long, default_value_t = 1.0, value_name = "MM")]
    plate_mm: f64,
    /// Gap between the plate and the side walls, mm.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    clearance_mm: f64,
    /// Distance from the back wall's inner face to the plate, mm.
    #[arg(long, default_value_t = 100.0, value_name = "MM")]
    depth_mm: f64,
    /// Wall thickness, mm.
    #[arg(long, default_value_t = 3.0, value_name = "MM")]
    wall_mm: f64,
    /// Four square 4.5 mm through-holes in the back wall for M4 screws (on the diagonals, a
    /// quarter of the plate side from the centre; the relief keeps clear of them).
    #[arg(long)]
    mount_holes: bool,
    /// STL only: ASCII instead of binary.
    #[arg(long)]
    ascii: bool,
    /// Also write a shaded preview picture (PNG) of the marker seen from the front and above.
    #[arg(long, value_name = "PNG")]
    preview: Option<PathBuf>,
    /// Output file: .stl or .3mf.
    out: PathBuf,
}

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
Each marker is --marker-mm wide (the outer edge of its black border: the marker length for
poses), in a quiet zone one cell wide (white; black with --invert) whose corners carry cut
marks; its dictionary and id are printed under it. The tiles fill each page row by row inside
the margins; the last line of each page says what it holds and has a 50 mm bar to check that it
printed at 100 % (print at actual size, no fit-to-page).

A PDF holds every page. An SVG holds one page: with more, OUT.svg becomes OUT-1.svg, OUT-2.svg...

Examples:
  seamark generate sheet --dict 4x4_50 --ids 0-11 --marker-mm 50 markers.pdf
  seamark generate sheet --dict 4x4_50 --ids 3,7 --marker-mm 100 --invert --paper a3 plates.svg")]
struct SheetArgs {
    /// Dictionary (a name from `seamark dictionaries`: DICT_4X4_50 or 4x4_50).
    #[arg(long)]
    dict: String,
    /// Marker ids: numbers and inclusive ranges, e.g. 0-11,20.
    #[arg(long)]
    ids: String,
    /// Marker side in millimetres (outer edge of the black border).
    #[arg(long, value_name = "MM")]
    marker_mm: f64,
    /// Paper: a4, a3 or letter (portrait).
    #[arg(long, default_value = "a4")]
    paper: String,
    /// Page margin in millimetres, left free for the printer.
    #[arg(long, default_value_t = 10.0, value_name = "M")]
    margin_mm: f64,
    /// Width of each marker's black border, in cells.
    #[arg(long, default_value_t = 1, value_name = "B")]
    border_bits: u32,
    /// White code on black (the pattern plate of a 3D binary marker).
    #[arg(long)]
    invert: bool,
    /// Output file: .pdf or .svg.
    out: PathBuf,
}

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
Lengths are in metres; the markers' ids run from --first-id row by row from the top-left, as
cv2.aruco.GridBoard((X, Y), M, S, dictionary, ids) numbers them, or are those of --ids (numbers
and inclusive ranges, row by row from the top-left, one per marker; with --rig all distinct).

PNG: the image of board.generateImage((W, H), marginSize=MARGIN, borderBits=B) (OpenCV 4.14),
byte for byte. Its size is --size WxH, or by default the board at --px-per-metre (margins added,
the height rounded up a pixel if OpenCV's rounding needs it); the PNG records that resolution
(pHYs), so it prints at true size. OpenCV 4.14 scales width and height separately and sizes the
markers by the width: at a --size wider than the board's proportions it cannot draw (neither
does seamark: the error gives the height that fits), and at a taller one it stretches the gaps
between rows (seamark warns: the rig then no longer describes the print).

SVG: the board at true size in millimetres, exact vector cells; the margin is --margin-px at
--px-per-metre.

--rig writes the board's rig file (JSON: dictionary and grid), for
  seamark detect --dict NAME --camera CAM --rig RIG.json ...

Examples:
  seamark generate board --dict 4x4_50 --markers-x 5 --markers-y 7 --marker-length 0.04 \\
      --separation 0.01 board.png --rig board.json
  seamark generate board --dict 4x4_50 --markers-x 5 --markers-y 7 --marker-length 0.04 \\
      --separation 0.01 --size 600x850 --margin-px 10 board.png
  seamark generate board --dict 4x4_50 --markers-x 3 --markers-y 2 --marker-length 0.1 \\
      --separation 0.02 --ids 40-42,7,3,12 dock.svg --rig dock.json")]
struct BoardArgs {
    /// Dictionary (a name from `seamark dictionaries`: DICT_4X4_50 or 4x4_50).
    #[arg(long)]
    dict: String,
    /// Markers per row.
    #[arg(long, value_name = "X")]
    markers_x: u32,
    /// Markers per column.
    #[arg(long, value_name = "Y")]
    markers_y: u32,
    /// Side of each marker in metres, its black border included.
    #[arg(long, value_name = "M")]
    marker_length: f64,
    /// Gap between neighbouring markers, in metres.
    #[arg(long, value_name = "S")]
    separation: f64,
    /// Id of the top-left marker.
    #[arg(long, default_value_t = 0, value_name = "K")]
    first_id: u32,
    /// The markers' ids instead, row by row from the top-left: numbers and inclusive ranges,
    /// e.g. 40-42,7,3,12 (one per marker).
    #[arg(long, value_name = "LIST", conflicts_with = "first_id")]
    ids: Option<String>,
    /// Resolution: pixels per metre (the default is 300 dpi).
    #[arg(long, default_value_t = 11811.0, value_name = "P")]
    px_per_metre: f64,
    /// PNG only: the image size in pixels, as OpenCV's generateImage((W, H)); overrides
    /// --px-per-metre.
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// White frame around the markers, in pixels (OpenCV's marginSize).
    #[arg(long, default_value_t = 0, value_name = "PX")]
    margin_px: u32,
    /// Width of each marker's black border, in cells.
    #[arg(long, default_value_t = 1, value_name = "B")]
    border_bits: u32,
    /// Also write the board's rig file (JSON) for `seamark detect --rig`.
    #[arg(long, value_name = "RIG.json")]
    rig: Option<PathBuf>,
    /// Output file: .png or .svg.
    out: PathBuf,
}

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
The format follows OUT's extension: .png (8-bit gray), .pgm (binary P5) or .svg. The PNG and
PGM hold exactly the pixels of cv2.aruco.generateImageMarker(dictionary, id, PX, borderBits=B)
(OpenCV 4.14), or 255 minus them with --invert. The SVG draws one unit per cell, PX pixels
wide or --mm millimetres for printing at true size, the white cells as one path (no hairline
gaps between neighbouring cells).

Examples:
  seamark generate marker --dict 4x4_50 --id 7 --size 600 marker7.png
  seamark generate marker --dict 4x4_50 --id 7 --mm 100 --invert marker7_3d.svg")]
struct MarkerArgs {
    /// Dictionary (a name from `seamark dictionaries`: DICT_4X4_50 or 4x4_50).
    #[arg(long)]
    dict: String,
    /// Marker id in the dictionary.
    #[arg(long)]
    id: usize,
    /// Side in pixels (at least the marker's cell count, n + 2 × border bits). Required for PNG
    /// and PGM; for SVG the drawing's width in CSS pixels unless --mm is given.
    #[arg(long, value_name = "PX")]
    size: Option<u32>,
    /// SVG only: the printed side in millimetres.
    #[arg(long, value_name = "MM")]
    mm: Option<f64>,
    /// Width of the black border, in cells.
    #[arg(long, default_value_t = 1, value_name = "B")]
    border_bits: u32,
    /// White on black: 255 minus OpenCV's image (the pattern plate of a 3D binary marker).
    #[arg(long)]
    invert: bool,
    /// Output file: .png, .pgm or .svg.
    out: PathBuf,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    match args.what {
        What::Marker(a) => marker(a),
        What::Board(a) => board(a),
        What::Sheet(a) => sheet_files(a),
        What::Enclosure(a) => enclosure_files(a),
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Png,
    Pgm,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, CliError> {
    by_extension(
        path,
        &[
            ("png", Format::Png),
            ("pgm", Format::Pgm),
            ("svg", Format::Svg),
        ],
    )
}

/// The choice of `choices` named by `path`'s extension (case-insensitive), or an error that
/// lists the extensions.
fn by_extension<T: Copy>(path: &Path, choices: &[(&str, T)]) -> Result<T, CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    choices
        .iter()
        .find(|(e, _)| Some(*e) == ext.as_deref())
        .map(|&(_, t)| t)
        .ok_or_else(|| {
            // ".a, .b or .c"
            let names: Vec<String> = choices.iter().map(|(e, _)| format!(".{e}")).collect();
            let list = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => names.join(""),
            };
            format!(
                "{}: the output's extension chooses the format: {list}",
                path.display()
            )
            .into()
        })
}

fn marker(a: MarkerArgs) -> Result<ExitCode, CliError> {
    let format = format_of(&a.out)?;
    let dict = PredefinedDictionary::from_name(&a.dict)?.get();
    let bytes = match format {
        Format::Png | Format::Pgm => {
            if a.mm.is_some() {
                return Err(
                    "--mm sets an SVG's printed size; a PNG or PGM has --size pixels".into(),
                );
            }
            let side = a
                .size
                .ok_or("--size PX is required for a PNG or PGM marker")?;
            let mut img = marker_image(dict, a.id, side, a.border_bits)?;
            if a.invert {
                img.pixels_mut().for_each(|p| p[0] = 255 - p[0]);
            }
            if format == Format::Png {
                png_bytes(&img)?
            } else {
                pgm_bytes(&img)
            }
        }
        Format::Svg => {
            let side = match (a.size, a.mm) {
                (_, Some(mm)) => SvgSide::Millimetres(mm),
                (Some(px), None) => SvgSide::Pixels(px),
                (None, None) => {
                    return Err("an SVG marker needs --mm (printed side) or --size (pixels)".into());
                }
            };
            marker_svg(dict, a.id, a.border_bits, side, a.invert)?.into_bytes()
        }
    };
    write_atomic_bytes(&a.out, &bytes)
        .map_err(|e| CliError::Message(format!("{}: {e}", a.out.display())))?;
    Ok(ExitCode::SUCCESS)
}

fn enclosure_files(a: EnclosureArgs) -> Result<ExitCode, CliError> {
    let three_mf = by_extension(&a.out, &[("stl", false), ("3mf", true)])?;
    if a.ascii && three_mf {
        return Err("--ascii is for STL; a 3MF is XML already".into());
    }
    if let Some(p) = &a.preview
        && format_of(p)? != Format::Png
    {
        return Err(format!("--preview {}: a .png picture", p.display()).into());
    }
    let dict = PredefinedDictionary::from_name(&a.dict)?.get();
    let shape = match a.shape.to_ascii_lowercase().as_str() {
        "square" => EnclosureShape::Square,
        "circle" => EnclosureShape::Circle,
        "hexagon" => EnclosureShape::Hexagon,
        other => return Err(format!("--shape {other}: square, circle or hexagon").into()),
    };
    let pattern = match a.pattern.to_ascii_lowercase().as_str() {
        "none" => BackPattern::None,
        "triangles" => BackPattern::Triangles,
        other => return Err(format!("--pattern {other}: none or triangles").into()),
    };
    let spec = EnclosureSpec {
        id: a.id,
        shape,
        pattern,
        pattern_side: a.pattern_side_mm,
        plate: a.plate_mm,
        clearance: a.clearance_mm,
        depth: a.depth_mm,
        wall: a.wall_mm,
        mount_holes: a.mount_holes,
    };
    let built = enclosure(dict, &spec)?;
    // The file must be a printable solid: checked here, before anything is written.
    let stats = check_solid(built.objects.iter().flat_map(|o| o.faces()))
        .map_err(|e| CliError::Message(format!("internal error: the mesh is not a solid: {e}")))?;
    let bytes = if three_mf {
        threemf_bytes(&threemf_model(&built.objects))?
    } else if a.ascii {
        stl_ascii(&built.objects).into_bytes()
    } else {
        stl_binary(
            &built.objects,
            &format!("seamark 3D marker {} id {}, mm", dict.name(), a.id),
        )
    };
    let preview = match &a.preview {
        Some(_) => {
            let view = View {
                yaw_deg: 30.0,
                pitch_deg: 35.0,
            };
            Some(png_bytes(&render(
                &built.objects,
                &[235, 70],
                255,
                view,
                3.0,
                5.0,
            ))?)
        }
        None => None,
    };
    write_atomic_bytes(&a.out, &bytes)
        .map_err(|e| CliError::Message(format!("{}: {e}", a.out.display())))?;
    if let (Some(path), Some(png)) = (&a.preview, preview) {
        write_atomic_bytes(path, &png)
            .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    }
    let [lo, hi] = stats.bbox;
    eprintln!(
        "seamark: {}: {} id {} 3D marker, {:.2} x {:.2} x {:.2} mm, {} triangles, {:.0} cm3; \
         {} island{} bridged ({} rib cell{}, ribs {:.2} mm wide), {} corner fill{}",
        a.out.display(),
        dict.name(),
        a.id,
        hi[0] - lo[0],
        hi[1] - lo[1],
        hi[2] - lo[2],
        stats.triangles,
        stats.volume / 1000.0,
        built.islands,
        if built.islands == 1 { "" } else { "s" },
        built.rib_cells,
        if built.rib_cells == 1 { "" } else { "s" },
        built.rib_width,
        built.corner_fillets,
        if built.corner_fillets == 1 { "" } else { "s" }
    );
    Ok(ExitCode::SUCCESS)
}

/// A 3MF package: the OPC content types, the root relationship and the model, stored.
fn threemf_bytes(model: &str) -> Result<Vec<u8>, CliError> {
    use std::io::Write as _;
    let err = |e: &dyn std::fmt::Display| CliError::Message(format!("3MF packaging: {e}"));
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, text) in [
        ("[Content_Types].xml", THREEMF_CONTENT_TYPES),
        ("_rels/.rels", THREEMF_RELS),
        ("3D/3dmodel.model", model),
    ] {
        zip.start_file(name, opts).map_err(|e| err(&e))?;
        zip.write_all(text.as_bytes()).map_err(|e| err(&e))?;
    }
    Ok(zip.finish().map_err(|e| err(&e))?.into_inner())
}

fn sheet_files(a: SheetArgs) -> Result<ExitCode, CliError> {
    let pdf = by_extension(&a.out, &[("pdf", true), ("svg", false)])?;
    let dict = PredefinedDictionary::from_name(&a.dict)?.get();
    let spec = SheetSpec {
        ids: parse_ids(&a.ids)?,
        marker_mm: a.marker_mm,
        paper: Paper::from_name(&a.paper)?,
        margin_mm: a.margin_mm,
        border_bits: a.border_bits,
        inverted: a.invert,
    };
    let layout = sheet(dict, &spec)?;
    let title = format!(
        "seamark: {} markers {}, {} mm",
        dict.name(),
        a.ids,
        a.marker_mm
    );
    // Every file is made before the first is written.
    let files: Vec<(PathBuf, Vec<u8>)> = if pdf {
        vec![(a.out.clone(), pages_pdf(&layout.pages, &title)?)]
    } else if layout.pages.len() == 1 {
        vec![(
            a.out.clone(),
            page_svg(&layout.pages[0], &title)?.into_bytes(),
        )]
    } else {
        let stem = a.out.with_extension("");
        layout
            .pages
            .iter()
            .enumerate()
            .map(|(i, page)| {
                let mut name = stem.clone().into_os_string();
                name.push(format!("-{}.svg", i + 1));
                Ok((PathBuf::from(name), page_svg(page, &title)?.into_bytes()))
            })
            .collect::<Result<_, seamark::Error>>()?
    };
    for (path, bytes) in &files {
        write_atomic_bytes(path, bytes)
            .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    }
    let names: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
    eprintln!(
        "seamark: {}: {} markers of {} at {} mm, {} per page ({} x {}), {} page{}",
        names.join(", "),
        spec.ids.len(),
        dict.name(),
        a.marker_mm,
        layout.grid[0] * layout.grid[1],
        layout.grid[0],
        layout.grid[1],
        layout.pages.len(),
        if layout.pages.len() == 1 { "" } else { "s" }
    );
    Ok(ExitCode::SUCCESS)
}

fn parse_size(text: &str) -> Result<(u32, u32), CliError> {
    let bad = || {
        CliError::from(format!(
            "--size {text}: expected WIDTHxHEIGHT in pixels, e.g. 600x850"
        ))
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    ))
}

fn board(a: BoardArgs) -> Result<ExitCode, CliError> {
    let format = format_of(&a.out)?;
    let dict = PredefinedDictionary::from_name(&a.dict)?.get();
    let board = GridBoard {
        markers_x: a.markers_x,
        markers_y: a.markers_y,
        marker_length: a.marker_length,
        separation: a.separation,
        first_id: a.first_id,
    };
    if !(a.px_per_metre.is_finite() && a.px_per_metre > 0.0) {
        return Err(format!("--px-per-metre {}: a positive number", a.px_per_metre).into());
    }
    // The listed ids, if any (u32: every dictionary has fewer than 2^32 markers).
    let ids: Option<Vec<u32>> = match &a.ids {
        None => None,
        Some(text) => Some(
            parse_ids(text)?
                .into_iter()
                .map(|id| u32::try_from(id).unwrap_or(u32::MAX))
                .collect(),
        ),
    };
    // Everything is made (and checked) before anything is written.
    let rig = a
        .rig
        .as_ref()
        .map(|_| match &ids {
            Some(ids) => board_rig_json_with_ids(dict, &board, ids),
            None => board_rig_json(dict, &board),
        })
        .transpose()?;
    let (w_m, h_m) = board.extent();
    let (bytes, what) = match format {
        Format::Png => {
            let (width, height) = match &a.size {
                Some(text) => parse_size(text)?,
                None => {
                    board_size_at_scale(dict, &board, a.px_per_metre, a.margin_px, a.border_bits)?
                }
            };
            let img = match &ids {
                Some(ids) => board_image_with_ids(
                    dict,
                    &board,
                    ids,
                    width,
                    height,
                    a.margin_px,
                    a.border_bits,
                )?,
                None => board_image(dict, &board, width, height, a.margin_px, a.border_bits)?,
            };
            // The scales OpenCV drew with (pixels per metre of board, margins excluded).
            let sx = f64::from(width - 2 * a.margin_px) / w_m;
            let sy = f64::from(height - 2 * a.margin_px) / h_m;
            if (sy - sx).abs() * h_m > 1.0 {
                eprintln!(
                    "seamark: warning: at {width}x{height} OpenCV's layout stretches the board: \
                     {sx:.1} pixels per metre across, {sy:.1} down, so the gaps between rows \
                     print {:.1} % larger than the rig says; --px-per-metre (or a height of \
                     about {}) keeps them true",
                    (sy / sx - 1.0) * 100.0,
                    (sx * h_m).round() as u32 + 2 * a.margin_px
                );
            }
            // The resolution printed with: the one asked for, or the one --size gives.
            let ppm = if a.size.is_some() { sx } else { a.px_per_metre };
            let what = format!("{width}x{height} pixels, {ppm:.1} pixels per metre");
            (png_bytes_with_scale(&img, ppm)?, what)
        }
        Format::Svg => {
            if a.size.is_some() {
                return Err(
                    "--size sets a PNG's pixels; an SVG board is drawn at true size".into(),
                );
            }
            let margin = f64::from(a.margin_px) / a.px_per_metre;
            let svg = match &ids {
                Some(ids) => board_svg_with_ids(dict, &board, ids, margin, a.border_bits, 1000.0)?,
                None => board_svg(dict, &board, margin, a.border_bits, 1000.0)?,
            };
            let what = format!(
                "{:.1}x{:.1} mm",
                (w_m + 2.0 * margin) * 1000.0,
                (h_m + 2.0 * margin) * 1000.0
            );
            (svg.into_bytes(), what)
        }
        Format::Pgm => return Err("a board is written as .png or .svg".into()),
    };
    write_atomic_bytes(&a.out, &bytes)
        .map_err(|e| CliError::Message(format!("{}: {e}", a.out.display())))?;
    if let (Some(path), Some(json)) = (&a.rig, rig) {
        write_atomic_bytes(path, json.as_bytes())
            .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    }
    let id_text = match &ids {
        Some(ids) => describe_ids(ids),
        None => format!(
            "{} to {}",
            board.first_id,
            u64::from(board.first_id) + board.count() - 1
        ),
    };
    eprintln!(
        "seamark: {}: {}x{} board of {} (ids {id_text}), {what}{}",
        a.out.display(),
        board.markers_x,
        board.markers_y,
        dict.name(),
        a.rig
            .as_ref()
            .map(|p| format!("; rig in {}", p.display()))
            .unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}

/// An 8-bit gray PNG that records its resolution (pHYs, pixels per metre) so it prints at true
/// size.
fn png_bytes_with_scale(img: &GrayImage, px_per_metre: f64) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    let err = |e: png::EncodingError| CliError::Message(format!("PNG encoding: {e}"));
    let mut enc = png::Encoder::new(&mut out, img.width(), img.height());
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let ppm = px_per_metre.round().clamp(1.0, f64::from(u32::MAX)) as u32;
    enc.set_pixel_dims(Some(png::PixelDimensions {
        xppu: ppm,
        yppu: ppm,
        unit: png::Unit::Meter,
    }));
    let mut w = enc.write_header().map_err(err)?;
    w.write_image_data(img.as_raw()).map_err(err)?;
    w.finish().map_err(err)?;
    Ok(out)
}

fn png_bytes(img: &GrayImage) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            ExtendedColorType::L8,
        )
        .map_err(|e| CliError::Message(format!("PNG encoding: {e}")))?;
    Ok(out)
}

/// Binary PGM (P5), 8 bits.
fn pgm_bytes(img: &GrayImage) -> Vec<u8> {
    let mut out = format!("P5\n{} {}\n255\n", img.width(), img.height()).into_bytes();
    out.extend_from_slice(img.as_raw());
    out
}
