//! What the bench concludes from the measured rows: Pareto fronts, the scene's own setting against the ray march
//! at equal error, each method's fastest setting under an error target, what the scene's and the default
//! settings cost against the fastest at their error, and whether the `quality: Auto` plans hold their targets.

use super::{BenchRow, Config};
use serde::Serialize;

/// How the ray march's time at a given error was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Interpolated (log time against log error) between two settings on the ray march's Pareto front.
    Interpolated,
    /// Even the cheapest ray march is at least this accurate: its time is an upper bound, the ratio a lower one.
    CheapestIsBetter,
    /// Not reached in the sweep: no ray march in it is this accurate. Its most accurate setting's time is a lower
    /// bound of the time it would need, and the ratio an upper bound. Nothing is extrapolated.
    BeyondSweep,
}

/// The scene's own (paper's) planes against the ray march, at equal I_s error.
#[derive(Clone, Debug, Serialize)]
pub struct EqualError {
    /// The scene.
    pub scene: String,
    /// The scene's own setting.
    pub label: String,
    /// Its method.
    pub method: &'static str,
    /// Which error: `I_s` or `I_s away from the lights`.
    pub metric: &'static str,
    /// Its relative RMSE of I_s.
    pub error: f64,
    /// Its time, ms.
    pub time_ms: f64,
    /// The ray march's time at that error, ms.
    pub raymarch_ms: f64,
    /// How `raymarch_ms` was found.
    pub interpolation: Interpolation,
    /// time_ms / raymarch_ms.
    pub ratio: f64,
    /// The same ratio on the scattering passes alone.
    pub scatter_ratio: Option<f64>,
}

/// The Pareto front of `points` (time, error): sorted by time, each point more accurate than every faster one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points.iter().copied().filter(|(t, e)| t.is_finite() && e.is_finite()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|last| p.1 < last.1) {
            front.push(p);
        }
    }
    front
}

/// The time a method with Pareto front `front` (time, error) needs for `error`, and how it was found.
pub fn time_at_error(front: &[(f64, f64)], error: f64) -> Option<(f64, Interpolation)> {
    let first = *front.first()?;
    if error >= first.1 {
        return Some((first.0, Interpolation::CheapestIsBetter));
    }
    let log_interp = |a: (f64, f64), b: (f64, f64)| {
        let (la, lb) = (a.1.max(1e-300).ln(), b.1.max(1e-300).ln());
        let s = if la == lb { 0.0 } else { (error.max(1e-300).ln() - la) / (lb - la) };
        (a.0.ln() + s * (b.0.ln() - a.0.ln())).exp()
    };
    for w in front.windows(2) {
        if error <= w[0].1 && error >= w[1].1 {
            // A point of the front is its own time, not one rounded through logarithms.
            let time = if error == w[1].1 { w[1].0 } else { log_interp(w[0], w[1]) };
            return Some((time, Interpolation::Interpolated));
        }
    }
    Some((front[front.len() - 1].0, Interpolation::BeyondSweep))
}

/// The paper's setting against the ray march's front, at equal I_s error: over the whole image, or (`away`)
/// away from the lights.
pub fn equal_error(rows: &[BenchRow], scene: &str, away: bool) -> Option<EqualError> {
    let error_of = |r: &BenchRow| if away { r.scatter_away.rel_rmse } else { r.scatter.rel_rmse };
    let paper = rows.iter().find(|r| r.scene == scene && r.config.paper)?;
    // The front leaves out the other rows that drew the scene's frame (its own setting measured again).
    let raymarch: Vec<&BenchRow> = rows
        .iter()
        .filter(|r| r.scene == scene && r.config.method == "raymarch")
        .filter(|r| std::ptr::eq(*r, paper) || r.image_hash != paper.image_hash)
        .collect();
    let front = pareto_front(&raymarch.iter().map(|r| (r.time_ms(), error_of(r))).collect::<Vec<_>>());
    let error = error_of(paper);
    let (raymarch_ms, interpolation) = time_at_error(&front, error)?;
    let scatter_front =
        pareto_front(&raymarch.iter().filter_map(|r| Some((r.scatter_ms?, error_of(r)))).collect::<Vec<_>>());
    let scatter_ratio = match (paper.scatter_ms, time_at_error(&scatter_front, error)) {
        (Some(p), Some((r, _))) if r > 0.0 => Some(p / r),
        _ => None,
    };
    Some(EqualError {
        scene: scene.to_owned(),
        label: paper.config.label.clone(),
        method: paper.config.method,
        metric: if away { "I_s away from the lights" } else { "I_s" },
        error,
        time_ms: paper.time_ms(),
        raymarch_ms,
        interpolation,
        ratio: paper.time_ms() / raymarch_ms,
        scatter_ratio,
    })
}

impl EqualError {
    /// The line `bench` prints for the scene.
    pub fn line(&self) -> String {
        let (relation, how) = match self.interpolation {
            Interpolation::Interpolated => ("=", "interpolated on the ray march's Pareto front"),
            Interpolation::CheapestIsBetter => (">=", "even the cheapest ray march in the sweep is this accurate"),
            Interpolation::BeyondSweep => (
                "<=",
                "the ray march's error is not reached in the sweep; its most accurate setting's time bounds it from \
                 below",
            ),
        };
        let goal = |bound: f64| match (self.interpolation, self.ratio <= bound) {
            (Interpolation::CheapestIsBetter, false) => "unknown (lower bound above)",
            (Interpolation::BeyondSweep, false) => "unknown (upper bound above)",
            (_, true) => "met",
            (Interpolation::Interpolated, false) => "not met",
        };
        format!(
            "{}: {} {} {:.2} ms at {} error {:.2}% vs raymarch {:.2} ms: ratio {relation} {:.3}{} (goal <= 1: {}; aim \
             <= 1/3: {}; {how})",
            self.scene,
            self.method,
            self.label,
            self.time_ms,
            self.metric,
            100.0 * self.error,
            self.raymarch_ms,
            self.ratio,
            self.scatter_ratio.map_or_else(String::new, |r| format!(", scattering passes alone {r:.3}")),
            goal(1.0),
            goal(1.0 / 3.0),
        )
    }
}

/// The I_s error at which [`fastest_under`] compares the methods: the 1%.
pub const ERROR_TARGET: f64 = 0.01;

/// Each method's fastest measured configuration whose I_s error is at most `target`, on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct FastestUnder {
    /// The scene.
    pub scene: String,
    /// The I_s relative RMSE target.
    pub target: f64,
    /// Per method (`planes`, `planes-fragment`, `raymarch`), its fastest setting at the target; `None` where no
    /// configuration of the method reaches it.
    pub methods: Vec<(&'static str, Option<Fastest>)>,
}

/// One method's fastest setting at an error target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fastest {
    /// The configuration's label.
    pub label: String,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// Its I_s relative RMSE.
    pub error: f64,
}

/// [`FastestUnder`] from the measured rows: no interpolation, no extrapolation.
pub fn fastest_under(rows: &[BenchRow], scene: &str, target: f64) -> FastestUnder {
    let methods = ["planes", "planes-fragment", "raymarch"]
        .into_iter()
        .map(|method| {
            let best = rows
                .iter()
                .filter(|r| r.scene == scene && r.config.method == method && r.scatter.rel_rmse <= target)
                .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))
                .map(|r| Fastest { label: r.config.label.clone(), time_ms: r.time_ms(), error: r.scatter.rel_rmse });
            (method, best)
        })
        .collect();
    FastestUnder { scene: scene.to_owned(), target, methods }
}

impl FastestUnder {
    /// The line `bench` prints for the scene: each method's fastest setting at the target, and the planes'
    /// time over the ray march's (the goal is at most 1).
    pub fn line(&self) -> String {
        let get = |m: &str| self.methods.iter().find(|(name, _)| *name == m).and_then(|(_, b)| b.as_ref());
        let parts: Vec<String> = self
            .methods
            .iter()
            .map(|(method, best)| match best {
                Some(f) => format!("{method} {} {:.2} ms ({:.2}%)", f.label, f.time_ms, 100.0 * f.error),
                None => format!("{method} not reached in the sweep"),
            })
            .collect();
        let ratio = match (get("planes"), get("raymarch")) {
            (Some(p), Some(r)) => {
                let ratio = p.time_ms / r.time_ms;
                format!("planes/raymarch {ratio:.3} (goal <= 1: {})", if ratio <= 1.0 { "met" } else { "not met" })
            }
            (Some(_), None) => "planes/raymarch: the ray march does not reach it in the sweep".to_owned(),
            (None, _) => "planes/raymarch: the planes do not reach it in the sweep".to_owned(),
        };
        format!("{}: fastest at I_s <= {:.0}%: {}; {ratio}", self.scene, 100.0 * self.target, parts.join("; "))
    }
}

/// The scene's own setting, or the default render settings, against the fastest configuration of the sweep, of
/// any method, that is at least as accurate in I_s.
#[derive(Clone, Debug, Serialize)]
pub struct OwnSettingCost {
    /// The scene.
    pub scene: String,
    /// `the scene's setting` or `the default settings`.
    pub which: &'static str,
    /// The setting.
    pub label: String,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// Its I_s relative RMSE.
    pub error: f64,
    /// The fastest configuration at or under that error: method and label.
    pub fastest: String,
    /// Its time, ms.
    pub fastest_ms: f64,
    /// time_ms / fastest_ms: at least 1; the goal is at most 1.25.
    pub ratio: f64,
    /// The other rows that drew the same frame ([`BenchRow::image_hash`]), left out of the comparison.
    pub same_frames: usize,
}

/// [`OwnSettingCost`] of the scene's own setting, from the measured rows; `None` without its row.
pub fn own_setting_cost(rows: &[BenchRow], scene: &str) -> Option<OwnSettingCost> {
    setting_cost(rows, scene, "the scene's setting", |c| c.paper)
}

/// [`OwnSettingCost`] of `RenderSettings::default()` on the scene, from the measured rows; `None` without its row.
pub fn default_settings_cost(rows: &[BenchRow], scene: &str) -> Option<OwnSettingCost> {
    setting_cost(rows, scene, "the default settings", |c| c.defaults)
}

fn setting_cost(
    rows: &[BenchRow],
    scene: &str,
    which: &'static str,
    is_it: impl Fn(&Config) -> bool,
) -> Option<OwnSettingCost> {
    let own = rows.iter().find(|r| r.scene == scene && is_it(&r.config))?;
    let error = own.scatter.rel_rmse;
    // Another row that drew the same frame is the same setting measured again: the two times differ by noise.
    let same_frame = |r: &BenchRow| !std::ptr::eq(r, own) && r.image_hash == own.image_hash;
    let fastest = rows
        .iter()
        .filter(|r| r.scene == scene && r.config.target.is_none() && r.scatter.rel_rmse <= error && !same_frame(r))
        .chain(std::iter::once(own))
        .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))?;
    let same_frames = rows.iter().filter(|r| r.scene == scene && same_frame(r)).count();
    Some(OwnSettingCost {
        scene: scene.to_owned(),
        which,
        label: format!("{} {}", own.config.method, own.config.label),
        time_ms: own.time_ms(),
        error,
        fastest: format!("{} {}", fastest.config.method, fastest.config.label),
        fastest_ms: fastest.time_ms(),
        ratio: own.time_ms() / fastest.time_ms(),
        same_frames,
    })
}

impl OwnSettingCost {
    /// The line `bench` prints for the scene.
    pub fn line(&self) -> String {
        format!(
            "{}: {} ({}) {:.2} ms at I_s {:.2}% costs {:.2}x the fastest at that error ({} {:.2} ms{}; goal <= \
             1.25: {})",
            self.scene,
            self.which,
            self.label,
            self.time_ms,
            100.0 * self.error,
            self.ratio,
            self.fastest,
            self.fastest_ms,
            match self.same_frames {
                0 => String::new(),
                1 => "; 1 row that drew the same frame left out".to_owned(),
                n => format!("; {n} rows that drew the same frame left out"),
            },
            if self.ratio <= 1.25 { "met" } else { "not met" }
        )
    }
}

/// A `quality: Auto` plan measured: whether its error holds the target, and what it costs against the fastest
/// swept configuration that reaches the target.
#[derive(Clone, Debug, Serialize)]
pub struct AutoCheck {
    /// The scene.
    pub scene: String,
    /// The error target.
    pub target: f64,
    /// What the plan chose.
    pub label: String,
    /// The plan's predicted I_s relative RMSE.
    pub predicted: f64,
    /// The measured one, against the reference.
    pub measured: f64,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// The measured GPU time of its scattering passes, ms.
    pub scatter_ms: Option<f64>,
    /// The plan's prediction of that time, ms.
    pub predicted_scatter_ms: Option<f64>,
    /// The fastest swept configuration at or under the target that draws another frame than the plan's
    /// ([`BenchRow::image_hash`]), and its time; `None` where none reaches it.
    pub fastest: Option<(String, f64)>,
}

impl AutoCheck {
    /// Whether the measured error is within the target.
    pub fn holds(&self) -> bool {
        self.measured <= self.target
    }

    /// The line `bench` prints.
    pub fn line(&self) -> String {
        let cost = match &self.fastest {
            Some((label, ms)) => {
                format!("{:.2}x the fastest swept setting under the target ({label} {ms:.2} ms)", self.time_ms / ms)
            }
            None => "no other swept setting reaches the target".to_owned(),
        };
        let scattering = match (self.scatter_ms, self.predicted_scatter_ms) {
            (Some(ms), Some(p)) => format!(" (scattering {ms:.2} ms, predicted {p:.2})"),
            _ => String::new(),
        };
        format!(
            "{}: auto {} predicted {:.2}%, measured {:.2}% ({}), {:.2} ms{scattering}, {cost}",
            self.scene,
            self.label,
            100.0 * self.predicted,
            100.0 * self.measured,
            if self.holds() { "holds" } else { "does not hold" },
            self.time_ms,
        )
    }
}

/// An [`AutoCheck`] per `auto` row of `scene` planned for one of [`super::AUTO_TARGETS`].
pub fn auto_checks(rows: &[BenchRow], scene: &str) -> Vec<AutoCheck> {
    rows.iter()
        .filter(|r| r.scene == scene && !r.config.paper && !r.config.defaults)
        .filter_map(|r| {
            let (target, predicted) = (r.config.target?, r.config.predicted?);
            // A swept row that drew the plan's frame is the plan measured again, not another setting.
            let fastest = rows
                .iter()
                .filter(|s| s.scene == scene && s.config.target.is_none() && s.scatter.rel_rmse <= target)
                .filter(|s| s.image_hash != r.image_hash)
                .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))
                .map(|s| (format!("{} {}", s.config.method, s.config.label), s.time_ms()));
            Some(AutoCheck {
                scene: scene.to_owned(),
                target,
                label: r.config.label.clone(),
                predicted,
                measured: r.scatter.rel_rmse,
                time_ms: r.time_ms(),
                scatter_ms: r.scatter_ms,
                predicted_scatter_ms: r.config.predicted_ms,
                fastest,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_only_improvements() {
        let front = pareto_front(&[(4.0, 0.1), (1.0, 0.5), (2.0, 0.6), (3.0, 0.2), (5.0, 0.15), (f64::NAN, 0.0)]);
        assert_eq!(front, vec![(1.0, 0.5), (3.0, 0.2), (4.0, 0.1)]);
    }

    #[test]
    fn time_at_error_interpolates_in_log_log() {
        let front = [(1.0, 0.4), (4.0, 0.1), (16.0, 0.025)];
        let (t, how) = time_at_error(&front, 0.2).unwrap();
        assert_eq!(how, Interpolation::Interpolated);
        // Error ∝ 1/t along this front, so error 0.2 is at t = 2.
        assert!((t - 2.0).abs() < 1e-12);
        // On a point of the front, exactly its time.
        let points = [(1.0, 0.4), (3.7, 0.0071), (16.0, 0.025 / 9.0)];
        assert_eq!(time_at_error(&points, 0.0071), Some((3.7, Interpolation::Interpolated)));
        assert_eq!(time_at_error(&front, 0.5), Some((1.0, Interpolation::CheapestIsBetter)));
        // Beyond the sweep the most accurate setting's time is a bound, never an extrapolation.
        assert_eq!(time_at_error(&front, 0.0125), Some((16.0, Interpolation::BeyondSweep)));
        assert!(time_at_error(&[], 0.1).is_none());
    }

    #[test]
    fn the_own_setting_is_not_compared_with_its_own_frame() {
        let configs = crate::bench::sweep(&shafts_render::FrameOptions::default(), true, None);
        let metrics = |x: f64| crate::metrics::ErrorMetrics {
            rel_rmse: x,
            max_error: 0.0,
            psnr_db: 0.0,
            compared: 1,
            skipped: 0,
            non_finite: 0,
        };
        let row = |config: usize, ms: f64, error: f64, image_hash: u64| BenchRow {
            scene: "s".into(),
            config: configs[config].clone(),
            gpu_ms: Some(ms),
            scatter_ms: Some(ms),
            cpu_ms: ms,
            plane_generation_ms: 0.0,
            planes_drawn: 0,
            quads_drawn: 0,
            image_hash,
            scatter: metrics(error),
            scatter_away: metrics(error),
            linear: metrics(error),
        };
        // configs[0] is the scene's own; a faster row drew its frame again, a slower one is another setting.
        let rows = [row(0, 10.0, 0.01, 7), row(1, 6.0, 0.01, 7), row(2, 9.0, 0.005, 8), row(3, 5.0, 0.02, 9)];
        let cost = own_setting_cost(&rows, "s").unwrap();
        assert_eq!((cost.fastest_ms, cost.same_frames), (9.0, 1));
        assert!(cost.line().contains("1 row that drew the same frame left out"), "{}", cost.line());
        // Without another row at its error the setting is its own fastest.
        let alone = own_setting_cost(&rows[..2], "s").unwrap();
        assert_eq!((alone.ratio, alone.same_frames), (1.0, 1));
    }
}
