//! `seamark simulate`: a seeded set of underwater images with ground truth (the library's
//! `simulate` module does the work; this writes the files).

use super::CliError;
use super::atomic::write_atomic_bytes;
use super::progress::{Progress, should_show};
use clap::Args as ClapArgs;
use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use indicatif::ProgressDrawTarget;
use seamark::PredefinedDictionary;
use seamark::simulate::{KindChoice, Simulation, SimulationOptions, camera_file_yaml};
use serde_json::json;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
Writes OUT_DIR/images/sim_NNNN.png (or .jpg where the scene is JPEG-compressed), or with
--clip FRAMES OUT_DIR/clips/clip_NNNN.y4m (30 fps, 4:2:0, along a vehicle path),
OUT_DIR/camera.yml (OpenCV FileStorage YAML, for `seamark detect --camera`) and
OUT_DIR/truth.json: per image its file, days since deployment, water, light, sensor and
compression parameters, and per marker the dictionary, id, kind (flat or 3d), enclosure
shape, side (m), corners (OpenCV's order: top-left, top-right, bottom-right, bottom-left;
pixel centres at integer coordinates), range (m), view angle, rvec / tvec and fouling level.
The same seed and options give the same files, on every target (exp, pow, ln, sin and cos
are correctly rounded, not the platform's maths library's).")]
pub struct Args {
    /// Seed of the set: it decides the camera and every scene.
    #[arg(long)]
    seed: u64,
    /// Number of images.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    count: u64,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
    /// Marker kinds, comma-separated: flat (printed on the structure), 3d (3D binary markers:
    /// a white plate with holes in front of a dark enclosure).
    #[arg(long, default_value = "flat,3d", value_delimiter = ',', value_parser = parse_kinds)]
    kinds: Vec<KindChoice>,
    /// Dictionary of the markers (a name from `seamark dictionaries`).
    #[arg(long, default_value = "4x4_50")]
    dict: String,
    /// Days since deployment for every image (fouling grows with it); default: each image its
    /// own age, 0 to 60 days.
    #[arg(long)]
    days: Option<f64>,
    /// Rays per pixel along each axis (2 = 4 rays per pixel; more is smoother and slower).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8))]
    samples: u32,
    /// Write COUNT y4m clips of this many frames each instead of still images: the vehicle
    /// approaches each scene, swaying, with its light; the truth lists per frame the markers
    /// wholly in view.
    #[arg(long, value_name = "FRAMES", value_parser = clap::value_parser!(u32).range(2..=100_000))]
    clip: Option<u32>,
    /// Replace a set already in OUT_DIR (its truth.json and images).
    #[arg(long)]
    overwrite: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Output directory (created if needed).
    out_dir: PathBuf,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .to_ascii_lowercase()
        .split_once('x')
        .map(|(w, h)| (w.trim().to_string(), h.trim().to_string()))
        .ok_or_else(|| format!("expected WIDTHxHEIGHT such as 1280x720, got '{s}'"))?;
    let num = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| format!("'{t}' is not a size in pixels"))
    };
    Ok((num(&w)?, num(&h)?))
}

fn parse_kinds(s: &str) -> Result<KindChoice, String> {
    KindChoice::from_name(s).map_err(|e| e.to_string())
}

fn encode(image: &image::RgbImage, jpeg_quality: Option<u8>) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    let (w, h) = image.dimensions();
    let res = match jpeg_quality {
        Some(q) => JpegEncoder::new_with_quality(&mut out, q).write_image(
            image.as_raw(),
            w,
            h,
            ExtendedColorType::Rgb8,
        ),
        None => {
            PngEncoder::new(&mut out).write_image(image.as_raw(), w, h, ExtendedColorType::Rgb8)
        }
    };
    res.map_err(|e| CliError::Message(format!("encoding an image: {e}")))?;
    Ok(out)
}

/// Renders clip `index` and writes it as `clips/clip_NNNN.y4m`; returns its truth.
fn write_clip(
    sim: &Simulation,
    index: u64,
    frames: u32,
    out: &std::path::Path,
) -> Result<serde_json::Value, CliError> {
    use seamark::y4m::{Ratio, Y4mHeader, Y4mWriter, rgb_to_420jpeg_chroma};
    let clip = sim.clip(index, frames);
    let dir = out.join("clips");
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::Message(format!("cannot create {}: {e}", dir.display())))?;
    let name = format!("clip_{index:04}.y4m");
    let (w, h) = (sim.options().width, sim.options().height);
    let mut header = Y4mHeader::new(w, h);
    header.frame_rate = Some(Ratio { num: 30, den: 1 });
    header.x_tags.push("COLORRANGE=FULL".into());
    let mut bytes = Vec::new();
    let mut writer = Y4mWriter::new(&mut bytes, header)?;
    for frame in &clip.frames {
        let luma = seamark::preprocess::gray::rgb_to_gray(frame);
        writer.write_frame(&luma, &rgb_to_420jpeg_chroma(frame))?;
    }
    drop(writer);
    write_atomic_bytes(&dir.join(&name), &bytes)?;
    let mut t = clip.truth;
    t["file"] = json!(format!("clips/{name}"));
    Ok(t)
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let dictionary = PredefinedDictionary::from_name(&args.dict)?;
    let mut kinds: Vec<KindChoice> = Vec::new();
    for k in &args.kinds {
        if !kinds.contains(k) {
            kinds.push(*k);
        }
    }
    let options = SimulationOptions {
        width: args.size.0,
        height: args.size.1,
        kinds: kinds.clone(),
        dictionary,
        days: args.days,
        samples: args.samples,
    };
    let sim = Simulation::new(args.seed, options)?;
    let out = &args.out_dir;
    let truth_path = out.join("truth.json");
    if truth_path.exists() && !args.overwrite {
        return Err(CliError::Message(format!(
            "{} already holds a simulated set (truth.json); choose another directory or pass \
             --overwrite",
            out.display()
        )));
    }
    let images_dir = out.join("images");
    std::fs::create_dir_all(&images_dir)
        .map_err(|e| CliError::Message(format!("cannot create {}: {e}", images_dir.display())))?;
    let (w, h) = args.size;
    write_atomic_bytes(
        &out.join("camera.yml"),
        camera_file_yaml(sim.camera(), w, h).as_bytes(),
    )?;
    let progress = if should_show(args.quiet, std::io::stderr().is_terminal()) {
        Progress::with_target(Some(args.count), ProgressDrawTarget::stderr())
    } else {
        Progress::hidden()
    };
    let mut images = Vec::new();
    for index in 0..args.count {
        if let Some(frames) = args.clip {
            images.push(write_clip(&sim, index, frames, out)?);
            progress.inc();
            continue;
        }
        let img = sim.image(index);
        let name = format!(
            "sim_{index:04}.{}",
            if img.jpeg_quality.is_some() {
                "jpg"
            } else {
                "png"
            }
        );
        let bytes = encode(&img.image, img.jpeg_quality)?;
        write_atomic_bytes(&images_dir.join(&name), &bytes)?;
        let mut t = img.truth;
        t["file"] = json!(format!("images/{name}"));
        images.push(t);
        progress.inc();
    }
    progress.finish();
    let cam = sim.camera();
    let kinds_names = &kinds;
    let truth = json!({
        "seed": args.seed,
        "count": args.count,
        "width": w,
        "height": h,
        "dictionary": dictionary.name(),
        "kinds": kinds_names.iter().map(|k| match k { KindChoice::Flat => "flat", KindChoice::Binary3d => "3d" }).collect::<Vec<_>>(),
        "days": args.days,
        "samples": args.samples,
        "clip_frames": args.clip,
        "camera": {
            "file": "camera.yml",
            "fx": cam.fx(), "fy": cam.fy(), "cx": cam.cx(), "cy": cam.cy(),
            "distortion": cam.distortion().coefficients(),
        },
        "images": images,
    });
    let text = serde_json::to_string_pretty(&truth)
        .map_err(|e| CliError::Message(format!("writing truth.json: {e}")))?;
    write_atomic_bytes(&truth_path, format!("{text}\n").as_bytes())?;
    // Markers in the truth: per image, or per frame of each clip.
    let count_markers = |v: &serde_json::Value| v["markers"].as_array().map_or(0, Vec::len);
    let markers: usize = truth["images"].as_array().map_or(0, |a| {
        a.iter()
            .map(|i| match i["frames"].as_array() {
                Some(frames) => frames.iter().map(count_markers).sum(),
                None => count_markers(i),
            })
            .sum()
    });
    let what = if args.clip.is_some() {
        "clips"
    } else {
        "images"
    };
    eprintln!(
        "seamark: wrote {} {what} with {markers} markers to {}",
        args.count,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
