//! `pareto.png`: error against time for each scene, one Pareto front per method, drawn with plotters' bitmap
//! backend and labelled with DejaVu Sans through plotters' `ab_glyph` text (the font is built in, so no system
//! fonts or fontconfig are needed).

use crate::bench::{AUTO_TARGETS, BenchReport, BenchRow, pareto_front};
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/fonts/DejaVuSans.ttf"));

fn register_font() -> Result<()> {
    static REGISTER: Once = Once::new();
    let mut result = Ok(());
    REGISTER.call_once(|| {
        result = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| anyhow!("the built-in DejaVu Sans font does not parse"));
    });
    result
}

/// Each method's colour.
fn colour(method: &str) -> RGBColor {
    match method {
        "planes" => RGBColor(31, 119, 180),
        "planes-fragment" => RGBColor(44, 160, 44),
        _ => RGBColor(214, 39, 40),
    }
}

const PANEL: (u32, u32) = (760, 560);

/// Draws the plot of `report` to `path` (PNG): one panel per scene, GPU frame time (log) against the relative RMSE
/// of I_s (log); every setting as a faint dot, each method's Pareto front as a line, the scene's own setting as a
/// black triangle.
///
/// # Errors
///
/// A drawing or encoding error.
pub fn pareto_png(path: &Path, report: &BenchReport) -> Result<()> {
    register_font()?;
    let n = report.scenes.len().max(1) as u32;
    let cols = n.min(2);
    let rows = n.div_ceil(cols);
    let (width, height) = (PANEL.0 * cols, PANEL.1 * rows + 40);
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (title, body) = root.split_vertically(40);
        title
            .titled(
                &format!(
                    "shafts bench{}: I_s error against {} time, on {}",
                    if report.quick { " --quick" } else { "" },
                    if report.timestamps { "GPU frame" } else { "CPU frame" },
                    report.adapter.split(" (").next().unwrap_or(&report.adapter)
                ),
                ("sans-serif", 20),
            )
            .map_err(|e| anyhow!("{e}"))?;
        let panels = body.split_evenly((rows as usize, cols as usize));
        for (panel, scene) in panels.iter().zip(&report.scenes) {
            let rows: Vec<&BenchRow> = report.rows.iter().filter(|r| r.scene == scene.scene).collect();
            draw_panel(panel, &format!("{} ({}×{})", scene.scene, scene.width, scene.height), &rows, report)?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    let image = image::RgbImage::from_raw(width, height, buffer).ok_or_else(|| anyhow!("plot buffer size"))?;
    crate::images::create_parent(path)?;
    image.save_with_format(path, image::ImageFormat::Png)?;
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    rows: &[&BenchRow],
    report: &BenchReport,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e:?}");
    let points: Vec<(f64, f64, &BenchRow)> = rows
        .iter()
        .map(|r| (r.time_ms(), r.scatter.rel_rmse, *r))
        .filter(|(t, e, _)| t.is_finite() && *t > 0.0 && e.is_finite() && *e > 0.0)
        .collect();
    if points.is_empty() {
        return Ok(());
    }
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (t, e, _) in &points {
        t0 = t0.min(*t);
        t1 = t1.max(*t);
        e0 = e0.min(*e);
        e1 = e1.max(*e);
    }
    let (t0, t1) = (t0 / 1.3, t1 * 1.3);
    let (e0, e1) = (e0 / 1.5, e1 * 1.5);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(70)
        .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(if report.timestamps { "GPU frame time (ms)" } else { "CPU frame time (ms)" })
        .y_desc("relative RMSE of I_s")
        .x_labels(10)
        .y_labels(10)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .y_label_formatter(&|v| format!("{:.1}%", 100.0 * v))
        .x_label_formatter(&|v| if *v >= 10.0 { format!("{v:.0}") } else { format!("{v:.2}") })
        .draw()
        .map_err(err)?;
    for method in ["planes", "planes-fragment", "raymarch"] {
        let c = colour(method);
        let mine: Vec<(f64, f64)> =
            points.iter().filter(|(_, _, r)| r.config.method == method).map(|(t, e, _)| (*t, *e)).collect();
        if mine.is_empty() {
            continue;
        }
        chart.draw_series(mine.iter().map(|&p| Circle::new(p, 2, c.mix(0.35).filled()))).map_err(err)?;
        let front = pareto_front(&mine);
        chart
            .draw_series(LineSeries::new(front.clone(), c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{method} (Pareto front)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart.draw_series(front.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
    }
    let paper: Vec<(f64, f64)> = points.iter().filter(|(_, _, r)| r.config.paper).map(|(t, e, _)| (*t, *e)).collect();
    chart
        .draw_series(paper.iter().map(|&p| TriangleMarker::new(p, 8, BLACK.filled())))
        .map_err(err)?
        .label("scene's own setting")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    let auto: Vec<(f64, f64)> =
        points.iter().filter(|(_, _, r)| r.config.target.is_some()).map(|(t, e, _)| (*t, *e)).collect();
    if !auto.is_empty() {
        let c = RGBColor(200, 0, 160);
        chart
            .draw_series(auto.iter().map(|&p| Cross::new(p, 7, c.stroke_width(2))))
            .map_err(err)?
            .label(format!("quality: Auto (targets {})", AUTO_TARGETS.map(|t| format!("{}%", 100.0 * t)).join(", ")))
            .legend(move |(x, y)| Cross::new((x + 10, y), 5, c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}
