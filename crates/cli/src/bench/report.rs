//! The bench's outputs: the terminal table, `bench.csv`, `bench.md`, and writing them with `bench.json` and
//! `pareto.png`.

use super::{BenchReport, BenchRow, pareto_front};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

pub(super) fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.3}%", 100.0 * v) } else { "inf".to_owned() }
}

/// The terminal table of `rows`.
pub fn table(rows: &[BenchRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<12} {:<16} {:<50} {:>9} {:>9} {:>9} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "scene",
        "method",
        "setting",
        "GPU ms",
        "scat. ms",
        "CPU ms",
        "I_s RMSE",
        "away",
        "I_c RMSE",
        "I_s max",
        "I_s dB",
        "I_c dB"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:<12} {:<16} {:<50} {:>9} {:>9} {:>9.2} {:>10} {:>10} {:>10} {:>10} {:>8.2} {:>8.2}",
            r.scene,
            r.config.method,
            r.config.label,
            fmt_opt(r.gpu_ms, 2),
            fmt_opt(r.scatter_ms, 2),
            r.cpu_ms,
            pct(r.scatter.rel_rmse),
            pct(r.scatter_away.rel_rmse),
            pct(r.linear.rel_rmse),
            pct(r.scatter.max_error),
            r.scatter.psnr_db,
            r.linear.psnr_db
        );
    }
    out
}

/// A record of `bench.csv`: times in ms to 4 decimals, errors as `f64`'s `Display` writes them (the shortest
/// digits that read back the same, no exponent; `inf`, `NaN`), empty fields for what a method does not have.
#[derive(Serialize)]
struct CsvRow<'a> {
    scene: &'a str,
    method: &'a str,
    setting: &'a str,
    scene_settings: bool,
    planes: Option<u32>,
    spacing: Option<&'a str>,
    grid: Option<String>,
    weights: Option<&'a str>,
    interpolation: Option<&'a str>,
    piece_degrees: Option<f32>,
    steps: Option<u32>,
    jitter: Option<bool>,
    scatter_resolution: &'a str,
    refine_edges: bool,
    gpu_ms: Option<String>,
    scatter_ms: Option<String>,
    cpu_ms: String,
    plane_generation_ms: String,
    planes_drawn: u32,
    quads_drawn: u32,
    #[serde(serialize_with = "display")]
    scatter_rel_rmse: f64,
    #[serde(serialize_with = "display")]
    scatter_max_error: f64,
    #[serde(serialize_with = "display")]
    scatter_psnr_db: f64,
    #[serde(serialize_with = "display")]
    scatter_away_rel_rmse: f64,
    #[serde(serialize_with = "display")]
    linear_rel_rmse: f64,
    #[serde(serialize_with = "display")]
    linear_max_error: f64,
    #[serde(serialize_with = "display")]
    linear_psnr_db: f64,
}

fn display<S: serde::Serializer>(v: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.collect_str(v)
}

impl<'a> CsvRow<'a> {
    fn new(r: &'a BenchRow) -> Self {
        let c = &r.config;
        let ms = |v: f64| format!("{v:.4}");
        Self {
            scene: &r.scene,
            method: c.method,
            setting: &c.label,
            scene_settings: c.paper,
            planes: c.planes,
            spacing: c.spacing.as_deref(),
            grid: c.grid.map(|g| format!("{}x{}", g[0], g[1])),
            weights: c.weights,
            interpolation: c.interpolation,
            piece_degrees: c.piece_degrees,
            steps: c.steps,
            jitter: c.jitter,
            scatter_resolution: c.resolution,
            refine_edges: c.refine_edges,
            gpu_ms: r.gpu_ms.map(ms),
            scatter_ms: r.scatter_ms.map(ms),
            cpu_ms: ms(r.cpu_ms),
            plane_generation_ms: ms(r.plane_generation_ms),
            planes_drawn: r.planes_drawn,
            quads_drawn: r.quads_drawn,
            scatter_rel_rmse: r.scatter.rel_rmse,
            scatter_max_error: r.scatter.max_error,
            scatter_psnr_db: r.scatter.psnr_db,
            scatter_away_rel_rmse: r.scatter_away.rel_rmse,
            linear_rel_rmse: r.linear.rel_rmse,
            linear_max_error: r.linear.max_error,
            linear_psnr_db: r.linear.psnr_db,
        }
    }
}

/// `bench.csv`: a header, then one record per row (quoted where a field needs it).
///
/// # Errors
///
/// None in practice: the records are written to memory.
pub fn csv(rows: &[BenchRow]) -> Result<String> {
    let mut writer = ::csv::Writer::from_writer(Vec::new());
    for r in rows {
        writer.serialize(CsvRow::new(r))?;
    }
    let bytes = writer.into_inner().map_err(|e| anyhow::anyhow!("writing bench.csv: {}", e.error()))?;
    Ok(String::from_utf8(bytes)?)
}

/// `bench.md`: a summary for the docs, with each method's Pareto-optimal settings and the scene's own.
pub fn markdown(report: &BenchReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Adapter: {}.", report.adapter);
    let _ = writeln!(
        out,
        "Command: `{}`; {} warm-up and {} measured frames per setting, medians; times are {}.\n",
        report.command,
        report.warmup,
        report.frames,
        if report.timestamps {
            "the larger of the GPU timestamps summed over the passes and the CPU wall time of the frame"
        } else {
            "CPU wall times (no timestamps)"
        }
    );
    for s in &report.scenes {
        let _ = writeln!(
            out,
            "### {} ({}×{}; reference {:.1} s on the CPU, {} pixels not converged; {} pixels near the light)\n",
            s.scene, s.width, s.height, s.reference.seconds, s.reference.not_converged, s.near_light_pixels
        );
        let _ = writeln!(
            out,
            "| method | setting | GPU ms | scattering ms | CPU ms | I_s rel. RMSE | away from the light | I_s max | I_s PSNR | I_c rel. RMSE | I_c PSNR |"
        );
        let _ = writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        let rows: Vec<&BenchRow> = report.rows.iter().filter(|r| r.scene == s.scene).collect();
        for method in ["planes", "planes-fragment", "raymarch", "auto"] {
            let mut mine: Vec<&&BenchRow> = rows.iter().filter(|r| r.config.method == method).collect();
            mine.sort_by(|a, b| a.time_ms().total_cmp(&b.time_ms()));
            let front = pareto_front(&mine.iter().map(|r| (r.time_ms(), r.scatter.rel_rmse)).collect::<Vec<_>>());
            for r in mine {
                let on_front = front.iter().any(|&(t, e)| t == r.time_ms() && e == r.scatter.rel_rmse);
                if !(on_front || r.config.paper || r.config.defaults || r.config.target.is_some()) {
                    continue;
                }
                let _ = writeln!(
                    out,
                    "| {} | {}{} | {} | {} | {:.2} | {} | {} | {} | {:.1} dB | {} | {:.1} dB |",
                    method,
                    r.config.label,
                    if on_front { "" } else { " (not Pareto-optimal)" },
                    fmt_opt(r.gpu_ms, 2),
                    fmt_opt(r.scatter_ms, 2),
                    r.cpu_ms,
                    pct(r.scatter.rel_rmse),
                    pct(r.scatter_away.rel_rmse),
                    pct(r.scatter.max_error),
                    r.scatter.psnr_db,
                    pct(r.linear.rel_rmse),
                    r.linear.psnr_db
                );
            }
        }
        let _ = writeln!(out);
        for e in s.equal_error.iter().chain(&s.equal_error_away) {
            let _ = writeln!(out, "- {}", e.line());
        }
        let _ = writeln!(out, "- {}", s.fastest.line());
        for c in s.own_cost.iter().chain(&s.default_cost) {
            let _ = writeln!(out, "- {}", c.line());
        }
        for a in &s.auto {
            let _ = writeln!(out, "- {}", a.line());
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out, "{}.", report.memory.line());
    out
}

pub(super) fn write_outputs(report: &BenchReport, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    write("bench.csv", csv(&report.rows)?)?;
    write("bench.json", serde_json::to_string_pretty(report)?)?;
    write("bench.md", markdown(report))?;
    crate::plot::pareto_png(&dir.join("pareto.png"), report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{Config, sweep};
    use crate::metrics::ErrorMetrics;
    use shafts_render::FrameOptions;

    #[test]
    fn the_csv_has_the_bench_columns() {
        let configs = sweep(&FrameOptions::default(), true, None);
        let metrics = |x: f64| ErrorMetrics {
            rel_rmse: x,
            max_error: f64::INFINITY,
            psnr_db: 12.5,
            compared: 7,
            skipped: 1,
            non_finite: 0,
        };
        let row = |config: &Config, gpu_ms| BenchRow {
            scene: "s".into(),
            config: config.clone(),
            gpu_ms,
            scatter_ms: gpu_ms,
            cpu_ms: 2.0 / 3.0,
            plane_generation_ms: 0.0,
            planes_drawn: 40,
            quads_drawn: 1234,
            image_hash: 0,
            scatter: metrics(1e-7),
            scatter_away: metrics(f64::NAN),
            linear: metrics(0.25),
        };
        let raymarch = configs.iter().find(|c| c.method == "raymarch").unwrap();
        let odd = Config { label: "a, \"b\"".into(), ..raymarch.clone() };
        let text = csv(&[row(&configs[1], Some(1.0)), row(&odd, None)]).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "scene,method,setting,scene_settings,planes,spacing,grid,weights,interpolation,piece_degrees,steps,jitter,\
             scatter_resolution,refine_edges,gpu_ms,scatter_ms,cpu_ms,plane_generation_ms,planes_drawn,quads_drawn,\
             scatter_rel_rmse,scatter_max_error,scatter_psnr_db,scatter_away_rel_rmse,linear_rel_rmse,\
             linear_max_error,linear_psnr_db"
        );
        let c = &configs[1];
        assert_eq!(
            lines[1],
            format!(
                "s,planes,{},false,{},uniform,10x10,point,xi,,,,full,false,1.0000,1.0000,0.6667,0.0000,40,1234,\
                 0.0000001,inf,12.5,NaN,0.25,inf,12.5",
                c.label,
                c.planes.expect("a planes setting counts its planes")
            )
        );
        assert_eq!(
            lines[2],
            "s,raymarch,\"a, \"\"b\"\"\",false,,,,,,,8,false,full,false,,,0.6667,0.0000,40,1234,0.0000001,inf,12.5,NaN,\
             0.25,inf,12.5"
        );
    }
}
