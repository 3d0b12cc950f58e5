//! `seamark detect`: markers (and poses) in images, directories and y4m video. Argument
//! handling and wiring only; detection is `seamark::Detector`, pose `seamark::pose`, batching
//! `batch.rs`.

use super::CliError;
use super::batch::{self, BatchArgs, ItemOutput, Payload, WorkItem};
use super::output::{Detected, PoseRecord, RigRecord};
use seamark::annotate::{AxesPoints, gray_to_rgb};
use seamark::pose::{self, Camera, ExifIntrinsics, ImageSizeCheck, PoseMethod};
use seamark::{
    CornerRefineMethod, Detector, DetectorParameters, Method, PredefinedDictionary, Select,
};
use std::path::PathBuf;
use std::process::ExitCode;

/// Pre-processing method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Detect on the image as it is.
    None,
    /// CLAHE (clip 2, 8×8 tiles), invert, normalise 0..255, 3×3 blur.
    Clahe,
    /// Normalise 0..255, invert.
    Normalize,
    /// For t = 0, 5, …, 255: inverse threshold at t, 3×3 blur, detect; keep the best t.
    Iterative,
    /// seamark's own for turbid, fouled water: candidates on thresholds 10, 20, …, 250 and, at
    /// half size, 5, 10, …, 250, both polarities; fused by place with id votes,
    /// verified cell by cell on the gray image, corners fitted to its edges (`--inverted` not
    /// needed)
    Underwater,
}

/// How the iterative method picks its threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SelectArg {
    /// The paper's rule: the first t with the most markers.
    First,
    /// The middle of the longest run of t with the most markers.
    Middle,
}

/// Corner refinement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RefineArg {
    /// The contour's integer corners (CORNER_REFINE_NONE).
    None,
    /// cornerSubPix on the gray image (CORNER_REFINE_SUBPIX).
    Subpix,
    /// Lines fitted to the contour's sides (CORNER_REFINE_CONTOUR).
    Contour,
}

/// Pose solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PoseArg {
    /// IPPE for squares: the best pose, its alternative (the flip) and the ambiguity ratio.
    Ippe,
    /// OpenCV's iterative Levenberg–Marquardt PnP from the same corners.
    Iterative,
}

#[derive(clap::Args, Debug)]
#[command(after_long_help = AFTER_HELP)]
pub struct Args {
    /// Marker dictionary: OpenCV's name (DICT_4X4_50) or the short form (4x4_50,
    /// apriltag_36h11, aruco_original), case-insensitive. `seamark dictionaries` lists them.
    #[arg(long, value_name = "NAME")]
    dict: String,

    /// Pre-processing before detection. For 3D (inverted, white-on-black) markers in turbid
    /// water: `clahe` — CLAHE 2.0/8×8, invert, normalise, 3×3 blur; `normalize` — normalise
    /// 0..255, invert; `iterative` — threshold sweep t = 0, 5, …, 255 (inverse threshold, 3×3
    /// blur, detect), keeping the t with most markers (reported as `threshold`).
    #[arg(long, value_enum, default_value_t = MethodArg::None)]
    method: MethodArg,

    /// Threshold choice of `--method iterative` among the thresholds with the most markers:
    /// `first` (the paper's rule, at the edge of the working range) or `middle` (the centre of
    /// the longest run: more accurate corners).
    #[arg(long, value_enum, default_value_t = SelectArg::First)]
    select: SelectArg,

    /// Also detect inverted (white-bordered) markers: OpenCV's detectInvertedMarker.
    #[arg(long)]
    inverted: bool,

    /// Corner refinement (OpenCV's cornerRefinementMethod) [default: none, or the
    /// cornerRefinementMethod of --params/--param].
    #[arg(long, value_enum)]
    refine: Option<RefineArg>,

    /// Aruco3 candidate search (OpenCV's useAruco3Detection). With OpenCV's default
    /// minMarkerLengthRatioOriginalImg = 0 nothing is downscaled; add e.g.
    /// `--param minMarkerLengthRatioOriginalImg=0.02` for the speed-up.
    #[arg(long)]
    aruco3: bool,

    /// Set a DetectorParameters field by OpenCV's name, e.g. `--param adaptiveThreshConstant=9`
    /// (repeatable; applied after --params and the flags above).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    param: Vec<String>,

    /// Read DetectorParameters from the YAML or JSON file OpenCV's
    /// DetectorParameters.writeDetectorParameters writes.
    #[arg(long = "params", value_name = "FILE")]
    params_file: Option<PathBuf>,

    /// Camera intrinsics for poses: an OpenCV FileStorage YAML/JSON file (camera_matrix,
    /// distortion_coefficients, image_width, image_height) or a ROS camera_info YAML. Without
    /// it, --marker-length uses intrinsics estimated from each image's EXIF focal length.
    #[arg(long, value_name = "FILE")]
    camera: Option<PathBuf>,

    /// Marker side length (the black square's edge) in metres: adds a `pose` to every marker.
    #[arg(long, value_name = "METRES")]
    marker_length: Option<f64>,

    /// Pose solver: `ippe` (IPPE-square; both solutions and their ambiguity) or `iterative`
    /// (OpenCV's SOLVEPNP_ITERATIVE).
    #[arg(long, value_enum, default_value_t = PoseArg::Ippe)]
    pose: PoseArg,

    /// A rig file (JSON or YAML): the markers fixed on one structure, with their corners in the
    /// structure's frame (`{"markers": [{"id": 3, "corners": [[x, y, z] x4]}, ...]}`) or an
    /// OpenCV grid board (`{"grid": {"markers_x": 5, "markers_y": 7, "marker_length": 0.04,
    /// "separation": 0.01, "first_id": 0}}`). Each record gets `rig`: the structure's pose from
    /// all its detected markers together (OpenCV's matchImagePoints + SOLVEPNP_ITERATIVE), or
    /// null. Needs --camera (or EXIF intrinsics); --marker-length is then optional.
    #[arg(long, value_name = "FILE")]
    rig: Option<PathBuf>,

    /// Which of OpenCV's reads of an image file to reproduce, byte for byte: `grayscale` is
    /// `imread(path, IMREAD_GRAYSCALE)` (JPEG: the luminance as libjpeg decodes it, PNG:
    /// libpng's RGB → gray), `color` is `cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`
    /// (JPEG: chroma upsampled and converted as libjpeg does, then cvtColor's weights)
    /// [default: grayscale for JPEG, color for every other format]. Video frames are luma.
    #[arg(long, value_enum, value_name = "READ")]
    read: Option<super::inputs::ReadArg>,

    #[command(flatten)]
    batch: BatchArgs,
}

const AFTER_HELP: &str = "\
Output (JSON lines, one object per image or video frame):
  {\"path\": ..., \"frame\": k, \"time_s\": t, \"width\": W, \"height\": H, \"method\": ..., \"dictionary\": ..., \"threshold\": t|null,
   \"markers\": [{\"id\": 23, \"corners\": [[x, y] x4], \"pose\": {...}}], \"elapsed_ms\": ...}
Corners follow OpenCV: pixel centres at integer coordinates; the marker's top-left, top-right,
bottom-right, bottom-left. A pose has rvec, tvec (metres), quaternion [w, x, y, z], distance,
reprojection_error (px) and, for IPPE, the alternative solution and ambiguity (best error / other).
With --rig, \"rig\": {\"rvec\", \"tvec\", \"quaternion\", \"distance\", \"markers\": [ids used],
\"reprojection_error\"}: rig frame -> camera frame, the rig file's unit; null if no rig marker is seen.
A bad input gives one record with \"error\" and processing goes on; the exit status is then 2.

Examples:
  seamark detect --dict 4x4_50 --method iterative samples/
  ffmpeg -i dive.mp4 -f yuv4mpegpipe - | seamark detect --dict 4x4_50 --method clahe -
  seamark detect --dict 6x6_250 --refine subpix --camera cam.yml --marker-length 0.15 --format csv img/
  seamark detect --dict 4x4_50 --camera cam.yml --rig station.json dive.y4m
  seamark detect --dict 4x4_50 --frames 9000..18000 dive.y4m       # frames 9000 to 17999
  seamark detect --dict 4x4_50 --shard \"$SLURM_ARRAY_TASK_ID/16\" archive/ > part_$SLURM_ARRAY_TASK_ID.jsonl
    (sbatch --array=0-15; Kubernetes: --shard \"$JOB_COMPLETION_INDEX/16\" with completions 16;
     cat part_0.jsonl ... part_15.jsonl is one run's output, but for elapsed_ms)";

/// Where poses get their intrinsics.
enum Intrinsics {
    /// No pose requested.
    None,
    /// A camera file.
    File(Camera),
    /// From each still's EXIF.
    Exif,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let dictionary = PredefinedDictionary::from_name(&args.dict)?;
    let mut params = DetectorParameters::default();
    if let Some(path) = &args.params_file {
        let text = seamark::io::limits::read_text_file(path)
            .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
        params.read_opencv_file(&text, &path.display().to_string())?;
    }
    if args.inverted {
        params.detect_inverted_marker = true;
    }
    if let Some(r) = args.refine {
        params.corner_refinement_method = match r {
            RefineArg::None => CornerRefineMethod::None,
            RefineArg::Subpix => CornerRefineMethod::Subpix,
            RefineArg::Contour => CornerRefineMethod::Contour,
        };
    }
    if args.aruco3 {
        params.use_aruco3_detection = true;
    }
    for assignment in &args.param {
        params.set_assignment(assignment)?;
    }
    let method = match args.method {
        MethodArg::None => Method::None,
        MethodArg::Clahe => Method::Clahe,
        MethodArg::Normalize => Method::Normalize,
        MethodArg::Iterative => Method::Iterative,
        MethodArg::Underwater => Method::Underwater,
    };
    let select = match args.select {
        SelectArg::First => Select::First,
        SelectArg::Middle => Select::Middle,
    };
    let detector = Detector::new(dictionary.get(), params)?.with_method(method, select);

    let pose_method = match args.pose {
        PoseArg::Ippe => PoseMethod::Ippe,
        PoseArg::Iterative => PoseMethod::Iterative,
    };
    let rig = match &args.rig {
        None => None,
        Some(path) => {
            let text = seamark::io::limits::read_text_file(path)
                .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
            let rig = pose::parse_rig_file(&text, &path.display().to_string())?;
            check_rig_dictionary(&rig, &dictionary, &path.display().to_string())?;
            if args.batch.format == batch::Format::Csv {
                return Err(CliError::Message(
                    "--rig writes the rig pose into JSON lines records; use --format jsonl".into(),
                ));
            }
            Some(rig)
        }
    };
    let wants_pose = args.marker_length.is_some() || rig.is_some();
    let intrinsics = match (&args.camera, wants_pose) {
        (Some(_), false) => {
            return Err(CliError::Message(
                "--camera needs --marker-length (the marker's side in metres) or --rig to compute \
                 poses"
                    .into(),
            ));
        }
        (Some(path), true) => {
            let text = seamark::io::limits::read_text_file(path)
                .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
            Intrinsics::File(pose::parse_camera_file(&text, &path.display().to_string())?)
        }
        (None, true) => Intrinsics::Exif,
        (None, false) => Intrinsics::None,
    };
    if let Some(l) = args.marker_length
        && !(l.is_finite() && l > 0.0)
    {
        return Err(CliError::Message(format!(
            "--marker-length must be a positive number of metres, got {l}"
        )));
    }
    let marker_length = args.marker_length.unwrap_or(0.0);
    let options = args.batch.options(args.marker_length.is_some());
    let dictionary_name = dictionary.name();
    let decode_params = super::inputs::decode_params(args.read, args.batch.max_pixels);
    let max_pixels = args.batch.max_pixels;

    let code = batch::run_batch(&args.batch.paths, &options, |item: WorkItem| {
        let (gray, capture_time, bytes) = match item.payload {
            Payload::Still(path) => {
                let bytes = super::inputs::read_image_file(&path, max_pixels)
                    .map_err(|e| format!("cannot read: {e}"))?;
                let decoded = seamark::decode::decode_with(&bytes, &decode_params)
                    .map_err(|e| e.to_string())?;
                let time = decoded.capture_time().map(|t| t.to_string());
                // The file's bytes are kept only for EXIF intrinsics (they are as large as a
                // frame: no need to hold them through detection otherwise).
                let bytes = matches!(intrinsics, Intrinsics::Exif).then_some(bytes);
                (decoded.image, time, bytes)
            }
            Payload::Frame(luma) => (luma, None, None),
        };
        let (w, h) = (gray.width(), gray.height());
        // The gray image is needed afterwards only for the annotated picture.
        let (detection, gray) = if item.annotate {
            (detector.detect(&gray), Some(gray))
        } else {
            (detector.detect_owned(gray), None)
        };
        let detection = detection.map_err(|e| e.to_string())?;
        let mut d = Detected::from_detection(w, h, method.name(), dictionary_name, &detection);
        d.capture_time = capture_time;
        let camera = match &intrinsics {
            Intrinsics::None => None,
            Intrinsics::File(camera) => {
                match camera.check_image_size(w, h) {
                    Ok(ImageSizeCheck::Matches) => Some(camera.clone()),
                    Ok(ImageSizeCheck::Unknown) => {
                        d.warnings.push("the camera file gives no image size; it was not checked against the image".into());
                        Some(camera.clone())
                    }
                    Err(e) => {
                        d.warnings.push(format!("{}; pose skipped", error_text(&e)));
                        None
                    }
                }
            }
            Intrinsics::Exif => match &bytes {
                None => {
                    d.warnings.push(
                        "no --camera file, and video frames carry no EXIF: pose skipped".into(),
                    );
                    None
                }
                Some(bytes) => match pose::intrinsics_from_exif(bytes, w, h, &item.path) {
                    Ok(ExifIntrinsics::Estimated(camera)) => {
                        if let pose::IntrinsicsSource::Exif(how) = camera.source() {
                            d.intrinsics = Some(format!("exif: {how}"));
                        }
                        Some(camera)
                    }
                    Ok(ExifIntrinsics::Unavailable(why)) => {
                        d.warnings.push(format!(
                            "no --camera file and no EXIF intrinsics ({why}): pose skipped"
                        ));
                        None
                    }
                    Err(e) => {
                        d.warnings.push(format!("{}; pose skipped", error_text(&e)));
                        None
                    }
                },
            },
        };
        if let Some(rig) = &rig {
            d.rig = Some(camera.as_ref().and_then(|camera| {
                let seen: Vec<(u32, [[f32; 2]; 4])> = detection
                    .markers
                    .iter()
                    .map(|m| (m.id, m.corners))
                    .collect();
                match pose::rig_pose(camera, rig, &seen) {
                    Ok(Some(p)) => Some(Box::new(RigRecord::from_rig_pose(&p))),
                    Ok(None) => None,
                    Err(e) => {
                        d.warnings
                            .push(format!("rig pose failed: {}", error_text(&e)));
                        None
                    }
                }
            }));
        }
        if let Some(camera) = camera.as_ref().filter(|_| args.marker_length.is_some()) {
            for (record, marker) in d.markers.iter_mut().zip(&detection.markers) {
                match pose::marker_pose(camera, marker_length, &marker.corners, pose_method) {
                    Ok(p) => {
                        let best = p.solution.pose;
                        record.pose = Some(PoseRecord::from_marker_pose(&p));
                        if item.annotate {
                            let a = pose::axes_points(camera, &best, marker_length);
                            let f = |p: [f64; 2]| [p[0] as f32, p[1] as f32];
                            record.axes = Some(AxesPoints {
                                origin: f(a[0]),
                                x: f(a[1]),
                                y: f(a[2]),
                                z: f(a[3]),
                            });
                        }
                    }
                    Err(e) => d.warnings.push(format!(
                        "marker {}: pose failed: {}",
                        marker.id,
                        error_text(&e)
                    )),
                }
            }
        }
        Ok(ItemOutput {
            canvas: gray.as_ref().map(gray_to_rgb),
            detected: d,
        })
    });
    Ok(code)
}

/// A rig whose file names a dictionary must match `--dict`, and its ids must exist in it.
fn check_rig_dictionary(
    rig: &pose::Rig,
    dictionary: &PredefinedDictionary,
    name: &str,
) -> Result<(), CliError> {
    if let Some(named) = rig.dictionary() {
        let theirs = PredefinedDictionary::from_name(named)
            .map_err(|e| CliError::Message(format!("{name}: field `dictionary`: {e}")))?;
        if theirs != *dictionary {
            return Err(CliError::Message(format!(
                "{name}: the rig's markers are from {}, but --dict is {}",
                theirs.name(),
                dictionary.name()
            )));
        }
    }
    let size = dictionary.get().len();
    if rig.max_id() as usize >= size {
        return Err(CliError::Message(format!(
            "{name}: marker id {} is not in {} (ids 0 to {})",
            rig.max_id(),
            dictionary.name(),
            size - 1
        )));
    }
    Ok(())
}

fn error_text(e: &seamark::Error) -> String {
    match e {
        seamark::Error::InvalidArgument(m)
        | seamark::Error::Decode(m)
        | seamark::Error::Format(m) => m.clone(),
    }
}
