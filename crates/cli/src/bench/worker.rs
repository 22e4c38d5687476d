//! The bench's worker processes: `shafts bench` run by itself on [`WORKER_CHUNK`] configurations of one scene.
//!
//! The parent hands its workers the reference in a file: one JSON line ([`ReferenceHeader`], the image size),
//! then I_s and the final linear image, `width × height` [`glam::DVec3`] each, as native-endian `f64` triplets
//! (the parent and its workers run on one machine).
//!
//! A worker writes one JSON line per configuration ([`WorkerRow`]): the configuration's index in the scene's
//! [`scene_configs`], which the parent computes too, and the measurements. Floats are JSON strings
//! ([`Float`]).

use super::{BenchRow, Config, SceneSetup, bench_frames, bench_size, measure, near_light_mask, scene_configs, warm_up};
use crate::args::BenchArgs;
use crate::metrics::ErrorMetrics;
use crate::progress::Progress;
use crate::scenes;
use anyhow::{Context, Result};
use glam::DVec3;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use shafts_render::Renderer;
use std::fmt::Write as _;
use std::path::Path;

/// How many configurations one worker process measures.
pub const WORKER_CHUNK: usize = 24;

/// The first line of the reference file.
#[derive(Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceHeader {
    width: u32,
    height: u32,
}

fn write_reference(path: &Path, (width, height): (u32, u32), scatter: &[DVec3], linear: &[DVec3]) -> Result<()> {
    let n = width as usize * height as usize;
    anyhow::ensure!(scatter.len() == n && linear.len() == n, "a reference of {width}×{height} pixels");
    let mut bytes = serde_json::to_vec(&ReferenceHeader { width, height })?;
    bytes.push(b'\n');
    bytes.extend_from_slice(bytemuck::cast_slice(scatter));
    bytes.extend_from_slice(bytemuck::cast_slice(linear));
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// A reference's size, I_s and linear image, as the parent hands them to its workers.
type ReferenceData = ((u32, u32), Vec<DVec3>, Vec<DVec3>);

fn read_reference(path: &Path) -> Result<ReferenceData> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let end = bytes.iter().position(|&b| b == b'\n').with_context(|| format!("{}: no header", path.display()))?;
    let ReferenceHeader { width, height } =
        serde_json::from_slice(&bytes[..end]).with_context(|| format!("{}: bad header", path.display()))?;
    let data = &bytes[end + 1..];
    let n = width as usize * height as usize;
    anyhow::ensure!(
        data.len() == 2 * n * size_of::<DVec3>(),
        "{}: {} bytes of pixels for {width}×{height}",
        path.display(),
        data.len()
    );
    let mut scatter: Vec<DVec3> = bytemuck::pod_collect_to_vec(data);
    let linear = scatter.split_off(n);
    Ok(((width, height), scatter, linear))
}

/// An `f64` of the worker protocol, as a string in Rust's shortest round-trip formatting (`0.1`, `2.5e-7`, `NaN`,
/// `inf`, `-inf`): JSON numbers have no NaN or infinities (serde_json writes them as `null`), and serde_json's
/// default float parsing may miss the last bit.
#[derive(Clone, Copy, Debug)]
struct Float(f64);

impl Serialize for Float {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(&format_args!("{:?}", self.0))
    }
}

impl<'de> Deserialize<'de> for Float {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map(Float).map_err(|_| serde::de::Error::custom(format!("`{text}` is not a number")))
    }
}

/// [`ErrorMetrics`] on the worker protocol.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkerMetrics {
    rel_rmse: Float,
    max_error: Float,
    psnr_db: Float,
    compared: usize,
    skipped: usize,
    non_finite: usize,
}

impl From<&ErrorMetrics> for WorkerMetrics {
    fn from(e: &ErrorMetrics) -> Self {
        Self {
            rel_rmse: Float(e.rel_rmse),
            max_error: Float(e.max_error),
            psnr_db: Float(e.psnr_db),
            compared: e.compared,
            skipped: e.skipped,
            non_finite: e.non_finite,
        }
    }
}

impl From<WorkerMetrics> for ErrorMetrics {
    fn from(e: WorkerMetrics) -> Self {
        Self {
            rel_rmse: e.rel_rmse.0,
            max_error: e.max_error.0,
            psnr_db: e.psnr_db.0,
            compared: e.compared,
            skipped: e.skipped,
            non_finite: e.non_finite,
        }
    }
}

/// One measured [`BenchRow`] as a worker writes it: the configuration's index and label, and the measurements.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkerRow {
    /// The index of the configuration in the scene's [`scene_configs`].
    config: usize,
    /// Its label, to check that the parent and the worker made the same configurations.
    label: String,
    gpu_ms: Option<Float>,
    scatter_ms: Option<Float>,
    cpu_ms: Float,
    plane_generation_ms: Float,
    planes_drawn: u32,
    quads_drawn: u32,
    image_hash: u64,
    scatter: WorkerMetrics,
    scatter_away: WorkerMetrics,
    linear: WorkerMetrics,
}

impl WorkerRow {
    fn new(config: usize, r: &BenchRow) -> Self {
        Self {
            config,
            label: r.config.label.clone(),
            gpu_ms: r.gpu_ms.map(Float),
            scatter_ms: r.scatter_ms.map(Float),
            cpu_ms: Float(r.cpu_ms),
            plane_generation_ms: Float(r.plane_generation_ms),
            planes_drawn: r.planes_drawn,
            quads_drawn: r.quads_drawn,
            image_hash: r.image_hash,
            scatter: (&r.scatter).into(),
            scatter_away: (&r.scatter_away).into(),
            linear: (&r.linear).into(),
        }
    }

    /// The row of `configs[self.config]` on `scene`.
    fn into_row(self, scene: &str, configs: &[Config]) -> Result<BenchRow> {
        let config = configs.get(self.config).with_context(|| format!("no configuration {}", self.config))?;
        anyhow::ensure!(
            config.label == self.label,
            "configuration {} is `{}` here and `{}` in the worker",
            self.config,
            config.label,
            self.label
        );
        Ok(BenchRow {
            scene: scene.to_owned(),
            config: config.clone(),
            gpu_ms: self.gpu_ms.map(|v| v.0),
            scatter_ms: self.scatter_ms.map(|v| v.0),
            cpu_ms: self.cpu_ms.0,
            plane_generation_ms: self.plane_generation_ms.0,
            planes_drawn: self.planes_drawn,
            quads_drawn: self.quads_drawn,
            image_hash: self.image_hash,
            scatter: self.scatter.into(),
            scatter_away: self.scatter_away.into(),
            linear: self.linear.into(),
        })
    }
}

/// Row `r` of configuration `index` as a line of the worker protocol.
fn row_line(index: usize, r: &BenchRow) -> Result<String> {
    Ok(serde_json::to_string(&WorkerRow::new(index, r))?)
}

/// Parses [`row_line`] back into a row of `configs`.
fn parse_row(line: &str, scene: &str, configs: &[Config]) -> Result<BenchRow> {
    serde_json::from_str::<WorkerRow>(line)
        .map_err(anyhow::Error::from)
        .and_then(|row| row.into_row(scene, configs))
        .with_context(|| format!("bad worker line `{line}`"))
}

/// Measures `configs` in child processes of [`WORKER_CHUNK`] configurations each (`shafts bench` run as a
/// worker), so that the driver's memory is given back between them.
pub(super) fn measure_in_workers(
    setup: &SceneSetup<'_>,
    configs: &[Config],
    args: &BenchArgs,
) -> Result<Vec<BenchRow>> {
    let exe = std::env::current_exe().context("finding the shafts executable for the bench workers")?;
    let dir = std::env::temp_dir().join(format!("shafts-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let reference = dir.join("reference.bin");
    write_reference(&reference, setup.size, setup.reference_scatter, setup.reference_linear)?;
    let progress = Progress::new(configs.len() as u64, format!("{}: sweep", setup.name));
    let mut rows = Vec::with_capacity(configs.len());
    for start in (0..configs.len()).step_by(WORKER_CHUNK) {
        let end = (start + WORKER_CHUNK).min(configs.len());
        progress.set_message(format!("{}: configurations {start}..{end}", setup.name));
        let out = dir.join(format!("rows-{start}.jsonl"));
        let mut command = std::process::Command::new(&exe);
        command.arg("bench").arg(setup.scene_arg);
        command.args(["--width", &setup.size.0.to_string(), "--height", &setup.size.1.to_string()]);
        command.args(["--frames", &setup.frames.1.to_string(), "--worker-range", &format!("{start}..{end}")]);
        command.arg("--worker-reference").arg(&reference).arg("--worker-out").arg(&out);
        if args.quick {
            command.arg("--quick");
        }
        let status = command.stdout(std::process::Stdio::null()).status().context("starting a bench worker")?;
        anyhow::ensure!(
            status.success(),
            "{}: the bench worker for configurations {start}..{end} failed: {status}",
            setup.name
        );
        let text = std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
        for line in text.lines() {
            rows.push(parse_row(line, setup.name, configs)?);
        }
        progress.inc((end - start) as u64);
    }
    let _ = std::fs::remove_dir_all(&dir);
    anyhow::ensure!(
        rows.len() == configs.len(),
        "the workers measured {} of {} configurations",
        rows.len(),
        configs.len()
    );
    Ok(rows)
}

/// `shafts bench` as a worker: measures configurations `START..END` of one scene's sweep against the reference in
/// `args.worker_reference` and writes one JSON line per configuration to `args.worker_out`.
///
/// # Errors
///
/// Missing or malformed worker arguments, or whatever measuring fails with.
pub fn run_worker(args: &BenchArgs) -> Result<()> {
    let (Some(reference), Some(range), Some(out), [scene_arg]) =
        (&args.worker_reference, &args.worker_range, &args.worker_out, args.scenes.as_slice())
    else {
        anyhow::bail!("a bench worker needs --worker-reference, --worker-range, --worker-out and one scene");
    };
    let (a, b) = range.split_once("..").context("--worker-range is START..END")?;
    let (start, end): (usize, usize) = (a.parse()?, b.parse()?);
    // The parent has printed the scene's warnings already.
    let (scene, _warnings) = scenes::load_with_warnings(scene_arg)?;
    let (size, scatter, linear) = read_reference(reference)?;
    anyhow::ensure!(
        size == bench_size(&scene, args),
        "the reference is {size:?}, the bench {:?}",
        bench_size(&scene, args)
    );
    let camera = scene.camera.for_image(size.0, size.1);
    let near_lights = near_light_mask(&scene, &camera, size.0, size.1);
    let configs = scene_configs(&scene, &camera, size, args.quick);
    let gpu = crate::render::gpu()?;
    let mut renderer = Renderer::new(gpu, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene)?;
    let name = scenes::short_name(&scene);
    let setup = SceneSetup {
        name: &name,
        scene_arg: scene_arg.as_path(),
        camera: &camera,
        size,
        frames: bench_frames(args),
        reference_scatter: &scatter,
        reference_linear: &linear,
        near_lights: &near_lights,
    };
    let mut text = String::new();
    if let Some(first) = configs.get(start) {
        warm_up(&mut renderer, &setup, first)?;
    }
    for (i, config) in configs.iter().enumerate().take(end).skip(start) {
        let row = measure(&mut renderer, &setup, config)?;
        let _ = writeln!(text, "{}", row_line(i, &row)?);
    }
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::sweep;
    use shafts_render::FrameOptions;

    fn row(configs: &[Config]) -> BenchRow {
        let metrics = |x: f64| ErrorMetrics {
            rel_rmse: x,
            max_error: f64::INFINITY,
            psnr_db: f64::NEG_INFINITY,
            compared: 7,
            skipped: 1,
            non_finite: usize::MAX,
        };
        BenchRow {
            scene: "s".into(),
            config: configs[3].clone(),
            gpu_ms: Some(1.0 / 3.0),
            scatter_ms: None,
            cpu_ms: 0.1 + 0.2,
            plane_generation_ms: -0.0,
            planes_drawn: 40,
            quads_drawn: u32::MAX,
            image_hash: u64::MAX - 1,
            scatter: metrics(f64::MIN_POSITIVE / 3.0),
            scatter_away: metrics(f64::NAN),
            linear: metrics(f64::MAX),
        }
    }

    /// Every bit of every float: `{:?}` prints an `f64` in its shortest round-trip form, `-0.0` and `NaN` too.
    fn bits(r: &BenchRow) -> String {
        format!("{r:?}")
    }

    #[test]
    fn worker_rows_round_trip_exactly() {
        let configs = sweep(&FrameOptions::default(), true, None);
        let row = row(&configs);
        let line = row_line(3, &row).unwrap();
        // Only the `None` is a JSON null.
        assert!(!line.contains('\n') && line.matches("null").count() == 1, "{line}");
        assert!(line.contains(r#""scatter_ms":null"#) && line.contains(r#""rel_rmse":"NaN""#), "{line}");
        let back = parse_row(&line, "s", &configs).unwrap();
        assert_eq!(bits(&back), bits(&row));
        assert_eq!(back.scatter_ms, None);
        assert_eq!(back.gpu_ms.map(f64::to_bits), row.gpu_ms.map(f64::to_bits));
        assert_eq!(back.plane_generation_ms.to_bits(), (-0.0f64).to_bits());
        assert!(back.scatter_away.rel_rmse.is_nan() && back.scatter.max_error == f64::INFINITY);
        assert_eq!(back.linear.psnr_db, f64::NEG_INFINITY);
        assert_eq!(back.scatter, row.scatter);
        // With every option set, too.
        let full = BenchRow { scatter_ms: Some(f64::NAN), ..row.clone() };
        assert_eq!(bits(&parse_row(&row_line(3, &full).unwrap(), "s", &configs).unwrap()), bits(&full));
    }

    #[test]
    fn bad_worker_lines_are_errors() {
        let configs = sweep(&FrameOptions::default(), true, None);
        let row = row(&configs);
        assert!(parse_row("3 1 2", "s", &configs).is_err());
        assert!(parse_row(&row_line(configs.len(), &row).unwrap(), "s", &configs).is_err());
        // Another configuration's label: the worker made other configurations.
        assert!(parse_row(&row_line(4, &row).unwrap(), "s", &configs).is_err());
        let line = row_line(3, &row).unwrap();
        assert!(parse_row(&line.replace("\"0.30000000000000004\"", "0.3"), "s", &configs).is_err());
        assert!(parse_row(&line.replace("\"0.30000000000000004\"", "\"x\""), "s", &configs).is_err());
    }

    #[test]
    fn references_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("reference.bin");
        let scatter: Vec<DVec3> = (0..6).map(|i| DVec3::new(f64::from(i), 1.0 / 3.0, f64::INFINITY)).collect();
        let linear: Vec<DVec3> = (0..6).map(|i| DVec3::new(-f64::from(i), f64::NAN, 1e-300)).collect();
        write_reference(&path, (3, 2), &scatter, &linear).unwrap();
        let ((w, h), s, l) = read_reference(&path).unwrap();
        assert_eq!((w, h), (3, 2));
        assert_eq!(format!("{s:?}"), format!("{scatter:?}"));
        assert_eq!(format!("{l:?}"), format!("{linear:?}"));
        assert!(write_reference(&path, (3, 3), &scatter, &linear).is_err());
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.pop();
        std::fs::write(&path, bytes).unwrap();
        assert!(read_reference(&path).is_err());
    }
}
