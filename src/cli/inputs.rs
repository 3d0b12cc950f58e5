//! Expanding the `PATH...` arguments into the list of inputs, before anything is processed.
//!
//! - A file is used whatever its extension (a `.y4m` extension, any case, makes it a video
//!   stream; anything else is a still image, and a file that is not an image becomes an error
//!   record when it is processed).
//! - A directory is walked recursively; its files with a supported extension
//!   ([`STILL_EXTENSIONS`] and `y4m`, case-insensitive) are taken in sorted order (paths compared
//!   component by component, so `a/b.png` comes before `a0.png`); other files and hidden entries
//!   (names starting with `.`) are skipped; symbolic links are followed, loops are not.
//! - `-` is a y4m stream on standard input (at most once).
//! - Arguments keep their order; a missing path or unreadable directory is an error for the
//!   whole run, reported before any processing.

use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

/// Extensions of still images taken from directories (lower case).
pub const STILL_EXTENSIONS: &[&str] = &[
    "png", "jpg", "jpeg", "tif", "tiff", "bmp", "pgm", "ppm", "pnm",
];

/// What an input holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// One image.
    Still,
    /// A YUV4MPEG2 video stream.
    Y4m,
}

/// Where an input's bytes come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A file.
    File(PathBuf),
    /// Standard input (`-`).
    Stdin,
}

/// One input, in processing order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    /// Where to read it.
    pub location: Location,
    /// The path as shown in records and messages (`-` for stdin).
    pub display: String,
    /// Still image or stream.
    pub kind: InputKind,
    /// File-name stem for annotated images, unique among the inputs (case-insensitively): the
    /// file stem, or where stems collide the shortest tail of the path that tells them apart
    /// (`a/img.png`, `a/img.jpg` → `img_png`, `img_jpg`; `a/x/img.png`, `b/x/img.png` →
    /// `a_x_img_png`, `b_x_img_png`), numbered `_1`, `_2` for the same file given twice.
    /// Stills are written as `<stem>.png`, frames as `<stem>_f<frame, 6 digits>.png`.
    pub annotate_stem: String,
}

/// The kind a directory entry with this name has, if seamark reads it.
pub fn kind_by_extension(path: &Path) -> Option<InputKind> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    if ext == "y4m" {
        Some(InputKind::Y4m)
    } else if STILL_EXTENSIONS.contains(&ext.as_str()) {
        Some(InputKind::Still)
    } else {
        None
    }
}

/// Expands the arguments (see the module documentation). The error message lists every missing
/// path at once.
pub fn expand(args: &[PathBuf]) -> Result<Vec<Input>, String> {
    let mut found: Vec<(Location, InputKind)> = Vec::new();
    let mut missing = Vec::new();
    let mut stdin_seen = false;
    for arg in args {
        if arg.as_os_str() == "-" {
            if stdin_seen {
                return Err("`-` (standard input) can be given only once".into());
            }
            stdin_seen = true;
            found.push((Location::Stdin, InputKind::Y4m));
            continue;
        }
        match fs::metadata(arg) {
            Err(_) => missing.push(arg.display().to_string()),
            Ok(m) if m.is_dir() => {
                let mut files = Vec::new();
                let mut visited = HashSet::new();
                walk(arg, &mut files, &mut visited)?;
                files.sort();
                if files.is_empty() {
                    return Err(format!(
                        "no images or y4m files in directory {} (extensions: {}, y4m)",
                        arg.display(),
                        STILL_EXTENSIONS.join(", ")
                    ));
                }
                for f in files {
                    let kind = kind_by_extension(&f).unwrap_or(InputKind::Still);
                    found.push((Location::File(f), kind));
                }
            }
            Ok(_) => {
                let kind = kind_by_extension(arg).unwrap_or(InputKind::Still);
                found.push((Location::File(arg.clone()), kind));
            }
        }
    }
    if !missing.is_empty() {
        return Err(format!("no such file or directory: {}", missing.join(", ")));
    }
    if found.is_empty() {
        return Err("no inputs given".into());
    }
    Ok(name_inputs(found))
}

/// Collects the supported files under `dir` (unsorted).
fn walk(dir: &Path, out: &mut Vec<PathBuf>, visited: &mut HashSet<PathBuf>) -> Result<(), String> {
    // Symbolic links are followed; a directory reached twice (a link loop) is walked once.
    if let Ok(canon) = fs::canonicalize(dir)
        && !visited.insert(canon)
    {
        return Ok(());
    }
    let entries =
        fs::read_dir(dir).map_err(|e| format!("cannot read directory {}: {e}", dir.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot read directory {}: {e}", dir.display()))?;
        if entry.file_name().to_string_lossy().starts_with('.') {
            continue;
        }
        let path = entry.path();
        match fs::metadata(&path) {
            Ok(m) if m.is_dir() => walk(&path, out, visited)?,
            // A file, or a broken link with a supported name: processing reports what is wrong.
            _ => {
                if kind_by_extension(&path).is_some() {
                    out.push(path);
                }
            }
        }
    }
    Ok(())
}

/// Display paths and unique annotation stems.
fn name_inputs(found: Vec<(Location, InputKind)>) -> Vec<Input> {
    let display = |l: &Location| match l {
        Location::File(p) => p.display().to_string(),
        Location::Stdin => "-".to_string(),
    };
    // Path components from the file name backwards (`a/b/img.png` → `img.png`, `b`, `a`).
    let parts: Vec<Vec<String>> = found
        .iter()
        .map(|(l, _)| match l {
            Location::File(p) => p
                .components()
                .rev()
                .filter_map(|c| match c {
                    std::path::Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
                    _ => None,
                })
                .collect(),
            Location::Stdin => vec!["stdin".to_string()],
        })
        .collect();
    let mut stems: Vec<String> = found
        .iter()
        .map(|(l, _)| match l {
            Location::File(p) => sanitize(&p.file_stem().unwrap_or_default().to_string_lossy()),
            Location::Stdin => "stdin".to_string(),
        })
        .collect();
    let suffix = |i: usize, k: usize| {
        let mut v: Vec<&str> = parts[i].iter().take(k).map(String::as_str).collect();
        v.reverse();
        sanitize(&v.join("_"))
    };
    // Colliding stems (case-insensitively): the shortest path suffix that tells them apart.
    let mut groups: HashMap<String, Vec<usize>> = HashMap::new();
    for (i, s) in stems.iter().enumerate() {
        groups.entry(s.to_lowercase()).or_default().push(i);
    }
    for group in groups.values().filter(|g| g.len() > 1) {
        let longest = group
            .iter()
            .map(|&i| parts[i].len())
            .max()
            .unwrap_or(1)
            .max(1);
        let mut chosen = None;
        for k in 1..=longest {
            let names: Vec<String> = group.iter().map(|&i| suffix(i, k)).collect();
            let distinct: HashSet<String> = names.iter().map(|n| n.to_lowercase()).collect();
            if distinct.len() == names.len() {
                chosen = Some(names);
                break;
            }
        }
        // The same file given twice: numbered below.
        let names = chosen.unwrap_or_else(|| group.iter().map(|&i| suffix(i, 1)).collect());
        for (&i, n) in group.iter().zip(names) {
            stems[i] = n;
        }
    }
    let mut counts: HashMap<String, usize> = HashMap::new();
    for s in &stems {
        *counts.entry(s.to_lowercase()).or_default() += 1;
    }
    let mut seen: HashMap<String, usize> = HashMap::new();
    for s in &mut stems {
        let key = s.to_lowercase();
        if counts[&key] > 1 {
            let k = seen.entry(key).or_default();
            *k += 1;
            *s = format!("{s}_{k}");
        }
    }
    found
        .into_iter()
        .zip(stems)
        .map(|((location, kind), annotate_stem)| Input {
            display: display(&location),
            location,
            kind,
            annotate_stem,
        })
        .collect()
}

/// A string made safe as a file name: path separators, dots and anything not alphanumeric,
/// `-` or `_` become `_`.
fn sanitize(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() {
        "input".to_string()
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::testutil::TempDir;

    fn touch(dir: &Path, rel: &str) -> PathBuf {
        let p = dir.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, b"x").unwrap();
        p
    }

    fn rel(dir: &Path, inputs: &[Input]) -> Vec<String> {
        inputs
            .iter()
            .map(|i| match &i.location {
                Location::File(p) => p.strip_prefix(dir).unwrap().to_string_lossy().into_owned(),
                Location::Stdin => "-".into(),
            })
            .collect()
    }

    #[test]
    fn directories_are_recursive_sorted_and_filtered() {
        let t = TempDir::new("inputs-dir");
        let d = t.path();
        for f in [
            "b.PNG",
            "a.jpg",
            "sub/z.tif",
            "sub/a.TIFF",
            "a0.bmp",
            "c.txt",
            ".hidden.png",
            ".git/x.png",
            "sub/deeper/v.Y4M",
            "p.pgm",
            "q.ppm",
            "r.pnm",
            "s.jpeg",
            "README",
        ] {
            touch(d, f);
        }
        let inputs = expand(&[d.to_path_buf()]).unwrap();
        assert_eq!(
            rel(d, &inputs),
            vec![
                "a.jpg",
                "a0.bmp",
                "b.PNG",
                "p.pgm",
                "q.ppm",
                "r.pnm",
                "s.jpeg",
                "sub/a.TIFF",
                "sub/deeper/v.Y4M",
                "sub/z.tif"
            ]
        );
        let kinds: Vec<InputKind> = inputs.iter().map(|i| i.kind).collect();
        assert_eq!(kinds.iter().filter(|k| **k == InputKind::Y4m).count(), 1);
        assert_eq!(inputs[8].kind, InputKind::Y4m);
        assert_eq!(inputs[0].display, d.join("a.jpg").display().to_string());
    }

    #[test]
    fn several_paths_keep_their_order_and_stdin() {
        let t = TempDir::new("inputs-order");
        let d = t.path();
        let z = touch(d, "z.png");
        let a = touch(d, "dir/a.png");
        let odd = touch(d, "notes.dat");
        let inputs = expand(&[z.clone(), "-".into(), d.join("dir"), odd.clone()]).unwrap();
        assert_eq!(
            rel(d, &inputs),
            vec!["z.png", "-", "dir/a.png", "notes.dat"]
        );
        assert_eq!(inputs[1].kind, InputKind::Y4m);
        assert_eq!(inputs[1].display, "-");
        // An explicitly named file with an unknown extension is still processed (as a still).
        assert_eq!(inputs[3].kind, InputKind::Still);
        assert_eq!(inputs[2].location, Location::File(a));
        let e = expand(&["-".into(), "-".into()]).unwrap_err();
        assert!(e.contains("only once"), "{e}");
    }

    #[test]
    fn missing_paths_are_all_reported() {
        let t = TempDir::new("inputs-missing");
        let ok = touch(t.path(), "ok.png");
        let e = expand(&[ok, t.path().join("nope.png"), t.path().join("gone/")]).unwrap_err();
        assert!(e.starts_with("no such file or directory: "), "{e}");
        assert!(e.contains("nope.png") && e.contains("gone"), "{e}");
        let empty = t.path().join("empty");
        fs::create_dir(&empty).unwrap();
        let e = expand(&[empty]).unwrap_err();
        assert!(e.contains("no images or y4m files"), "{e}");
        assert!(expand(&[]).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn symlink_loops_are_walked_once() {
        let t = TempDir::new("inputs-loop");
        let d = t.path();
        touch(d, "sub/a.png");
        std::os::unix::fs::symlink(d, d.join("sub/loop")).unwrap();
        let inputs = expand(&[d.to_path_buf()]).unwrap();
        assert_eq!(rel(d, &inputs), vec!["sub/a.png"]);
    }

    #[test]
    fn annotation_stems_are_unique() {
        let t = TempDir::new("inputs-stems");
        let d = t.path();
        touch(d, "a/img.png");
        touch(d, "a/IMG.jpg");
        touch(d, "c/other.png");
        touch(d, "dive.y4m");
        touch(d, "p/x/shot.png");
        touch(d, "q/x/shot.png");
        let inputs = expand(&[d.to_path_buf(), d.join("c/other.png"), "-".into()]).unwrap();
        let stems: Vec<&str> = inputs.iter().map(|i| i.annotate_stem.as_str()).collect();
        assert_eq!(
            stems,
            vec![
                "IMG_jpg",
                "img_png",
                "other_png_1",
                "dive",
                "p_x_shot_png",
                "q_x_shot_png",
                "other_png_2",
                "stdin"
            ]
        );
        let unique: HashSet<String> = stems.iter().map(|s| s.to_lowercase()).collect();
        assert_eq!(unique.len(), stems.len());
    }
}

/// `--read`: which of OpenCV's two reads of an image file to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReadArg {
    /// `imread(path, IMREAD_GRAYSCALE)`: each format's own gray (JPEG: the luminance as
    /// libjpeg decodes it; PNG: libpng's RGB → gray; others: OpenCV's own weights).
    Grayscale,
    /// `cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`: the colour image (JPEG: chroma
    /// upsampled and converted as libjpeg does) reduced with cvtColor's weights.
    Color,
}

impl ReadArg {
    /// The decoder's read.
    pub fn read(self) -> seamark::decode::Read {
        match self {
            ReadArg::Grayscale => seamark::decode::Read::Grayscale,
            ReadArg::Color => seamark::decode::Read::Color,
        }
    }
}

/// Decode parameters for `--read` (none: JPEG read as grayscale, other formats as colour) and
/// `--max-pixels`.
pub fn decode_params(read: Option<ReadArg>, max_pixels: u64) -> seamark::decode::DecodeParams {
    seamark::decode::DecodeParams {
        read: read.map(ReadArg::read),
        max_pixels,
        ..seamark::decode::DecodeParams::default()
    }
}

/// Reads a still image file whole, refusing one too large for `max_pixels` unread
/// ([`seamark::io::limits::max_image_file_bytes`]).
pub fn read_image_file(path: &Path, max_pixels: u64) -> std::io::Result<Vec<u8>> {
    seamark::io::limits::read_file_limited(
        path,
        seamark::io::limits::max_image_file_bytes(max_pixels),
    )
}
