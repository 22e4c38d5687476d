//! IES LM-63 photometric profiles, converted into illumination maps that keep their absolute candela.
//!
//! An IES file is a measured table of candela over vertical angles γ (from the nadir, the luminaire's axis) and
//! horizontal angles C (around it): exactly the I(θ,Φ) of the paper. The `eulumdat` crate parses the file; this
//! module checks the table, applies the file's candela multiplier and ballast factor, and resamples it:
//!
//! - for a spot light, into the projective square of [`shafts_model::light`] ([`IesProfile::to_spot_map`]);
//! - for a point light, into its latitude–longitude map ([`IesProfile::to_latlong_map`]).
//!
//! The luminaire's nadir is the light's local −Z (θ = γ) and C = 0 is local +X with C growing towards local +Y
//! (Φ = C). Each map is normalised to a peak of 1 and comes with the table's peak candela ([`IesMap`]), so a light
//! whose intensity is that peak reproduces the table: `intensity × map(θ,Φ) = candela(γ = θ, C = Φ)`.
//!
//! Supported: photometric type C (almost every architectural file) with any of LM-63's horizontal symmetries
//! (a single C-plane, 0–90°, 0–180°, 90–270°, full 0–360°). Types A and B are rejected. TILT data is read but not
//! applied (it describes lamp-tilt corrections for a mounting the scene does not know). The ballast-lamp factor of
//! pre-2019 files is ignored.

use crate::error::{AssetKind, Location, SceneError};
use shafts_model::IlluminationMap;
use std::path::Path;

/// The most vertical or horizontal angles a profile may have (real files have a few hundred at most).
const MAX_ANGLES: usize = 100_000;

/// How the horizontal angles of a type C profile cover the circle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HorizontalSymmetry {
    /// One C-plane: rotationally symmetric about the axis.
    Rotational,
    /// C from 0 to 90°, mirrored into the other quadrants.
    Quadrant,
    /// C from 0 to 180°, mirrored across the 0–180° plane.
    Bilateral0To180,
    /// C from 90 to 270°, mirrored across the 90–270° plane.
    Bilateral90To270,
    /// Any other range, taken as periodic over 360°.
    Full,
}

/// A type C photometric table in absolute candela.
#[derive(Clone, Debug, PartialEq)]
pub struct IesProfile {
    vertical_degrees: Vec<f64>,
    horizontal_degrees: Vec<f64>,
    /// `candela[h][v]`, multiplier and ballast factor applied.
    candela: Vec<Vec<f64>>,
    symmetry: HorizontalSymmetry,
}

/// An illumination map made from a profile, normalised to a peak of 1, and the candela that peak stands for.
#[derive(Clone, Debug, PartialEq)]
pub struct IesMap {
    /// The map, texel values in [0, 1].
    pub map: IlluminationMap,
    /// The profile's peak intensity, candela: the light intensity that makes `intensity × map` the table.
    pub peak_candela: f32,
}

impl IesProfile {
    /// Parses LM-63 text (1991, 1995, 2002 or 2019). Errors say what is wrong with the table.
    pub fn parse(text: &str) -> Result<Self, String> {
        precheck_counts(text)?;
        let data = eulumdat::IesParser::parse_to_ies_data(text).map_err(|e| e.to_string())?;
        if data.photometric_type != eulumdat::PhotometricType::TypeC {
            return Err(format!("photometric type {:?} is not supported (only type C)", data.photometric_type));
        }
        let scale = data.multiplier * data.ballast_factor;
        if !(data.multiplier.is_finite() && data.multiplier > 0.0) {
            return Err(format!("candela multiplier {} must be finite and > 0", data.multiplier));
        }
        if !(data.ballast_factor.is_finite() && data.ballast_factor > 0.0) {
            return Err(format!("ballast factor {} must be finite and > 0", data.ballast_factor));
        }
        let v = data.vertical_angles;
        let h = data.horizontal_angles;
        if v.is_empty() || h.is_empty() {
            return Err(format!("{} vertical and {} horizontal angles: need at least one of each", v.len(), h.len()));
        }
        check_angles("vertical", &v, 0.0, 180.0)?;
        check_angles("horizontal", &h, 0.0, 360.0)?;
        let mut candela = Vec::with_capacity(h.len());
        for (i, row) in data.candela_values.iter().enumerate() {
            if row.len() != v.len() {
                return Err(format!("C-plane {i} has {} values for {} vertical angles", row.len(), v.len()));
            }
            if let Some(bad) = row.iter().find(|c| !(c.is_finite() && **c >= 0.0)) {
                return Err(format!("candela value {bad} in C-plane {i} is not a finite value >= 0"));
            }
            candela.push(row.iter().map(|c| c * scale).collect::<Vec<f64>>());
        }
        if candela.len() != h.len() {
            return Err(format!("{} C-planes of candela for {} horizontal angles", candela.len(), h.len()));
        }
        // The renderer works in f32: a value past its range would become infinite there.
        if let Some(bad) = candela.iter().flatten().find(|c| !(c.is_finite() && **c <= f64::from(f32::MAX))) {
            return Err(format!("candela value {bad} (after the multiplier) is beyond the f32 range of the renderer"));
        }
        let symmetry = symmetry_of(&h);
        Ok(Self { vertical_degrees: v, horizontal_degrees: h, candela, symmetry })
    }

    /// Parses an IES file's bytes; non-UTF-8 files are read as ISO-8859-1, as many are. `path` names the file in
    /// errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, SceneError> {
        let text = match std::str::from_utf8(bytes) {
            Ok(s) => std::borrow::Cow::Borrowed(s),
            Err(_) => std::borrow::Cow::Owned(bytes.iter().map(|&b| char::from(b)).collect::<String>()),
        };
        Self::parse(&text).map_err(|message| SceneError::asset(AssetKind::Ies, Location::file(path), message))
    }

    /// Reads and parses an IES file.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let bytes = std::fs::read(path).map_err(|e| SceneError::read(path, e))?;
        Self::from_bytes(&bytes, path)
    }

    /// Vertical angles γ, degrees from the nadir, increasing.
    pub fn vertical_degrees(&self) -> &[f64] {
        &self.vertical_degrees
    }

    /// Horizontal angles C, degrees, increasing.
    pub fn horizontal_degrees(&self) -> &[f64] {
        &self.horizontal_degrees
    }

    /// The table, `candela()[h][v]`, in absolute candela.
    pub fn candela(&self) -> &[Vec<f64>] {
        &self.candela
    }

    /// How the horizontal angles cover the circle.
    pub fn symmetry(&self) -> HorizontalSymmetry {
        self.symmetry
    }

    /// The largest value in the table, candela.
    pub fn peak_candela(&self) -> f64 {
        self.candela.iter().flatten().fold(0.0, |m, &c| m.max(c))
    }

    /// The intensity towards (γ, C), degrees, candela: bilinear in the table, with the profile's symmetry applied
    /// to C, and 0 outside its vertical range.
    pub fn candela_at(&self, gamma_degrees: f64, c_degrees: f64) -> f64 {
        let v = &self.vertical_degrees;
        let (v0, v1) = (v[0], v[v.len() - 1]);
        const EPS: f64 = 1e-9;
        if !(gamma_degrees >= v0 - EPS && gamma_degrees <= v1 + EPS) {
            return 0.0;
        }
        let (vi, vt) = bracket(v, gamma_degrees.clamp(v0, v1));
        let column = |row: &[f64]| lerp(row[vi], row[(vi + 1).min(v.len() - 1)], vt);
        let h = &self.horizontal_degrees;
        if h.len() == 1 {
            return column(&self.candela[0]);
        }
        let c = c_degrees.rem_euclid(360.0);
        let c = match self.symmetry {
            HorizontalSymmetry::Rotational => return column(&self.candela[0]),
            HorizontalSymmetry::Quadrant => {
                let c = if c > 180.0 { 360.0 - c } else { c };
                if c > 90.0 { 180.0 - c } else { c }
            }
            HorizontalSymmetry::Bilateral0To180 => {
                if c > 180.0 {
                    360.0 - c
                } else {
                    c
                }
            }
            HorizontalSymmetry::Bilateral90To270 => {
                if c < 90.0 {
                    180.0 - c
                } else if c > 270.0 {
                    540.0 - c
                } else {
                    c
                }
            }
            HorizontalSymmetry::Full => {
                // Periodic: between the last angle and the first + 360°, interpolate towards the first plane.
                let (h0, hn) = (h[0], h[h.len() - 1]);
                let c = if c < h0 { c + 360.0 } else { c };
                if c > hn {
                    let span = h0 + 360.0 - hn;
                    let t = if span > EPS { ((c - hn) / span).clamp(0.0, 1.0) } else { 0.0 };
                    return lerp(column(&self.candela[h.len() - 1]), column(&self.candela[0]), t);
                }
                c
            }
        };
        let (hi, ht) = bracket(h, c.clamp(h[0], h[h.len() - 1]));
        lerp(column(&self.candela[hi]), column(&self.candela[(hi + 1).min(h.len() - 1)]), ht)
    }

    /// The widest vertical angle, degrees, at which some C-plane still reaches `fraction` of the peak: a natural
    /// outer cone angle for a spot light using this profile.
    pub fn cutoff_degrees(&self, fraction: f64) -> f64 {
        let threshold = fraction * self.peak_candela();
        let mut widest: f64 = 0.0;
        for row in &self.candela {
            for (g, c) in self.vertical_degrees.iter().zip(row) {
                if *c >= threshold && *c > 0.0 {
                    widest = widest.max(*g);
                }
            }
        }
        widest
    }

    /// The profile in a spot light's projective mapping, `resolution` × `resolution` texels, for a spot with outer
    /// half-angle `outer_angle` radians: texel (u, v) holds the candela towards the direction that
    /// [`shafts_model::Light::map_uv`] sends to (u, v), over the peak.
    pub fn to_spot_map(&self, outer_angle: f32, resolution: u32) -> IesMap {
        let tan_outer = f64::from(outer_angle).tan();
        self.map_with(resolution, resolution, |u, v| {
            let x = (2.0 * u - 1.0) * tan_outer;
            let y = (1.0 - 2.0 * v) * tan_outer;
            ((x * x + y * y).sqrt().atan().to_degrees(), y.atan2(x).to_degrees())
        })
    }

    /// The profile in a point light's latitude–longitude mapping, `2·height` × `height` texels: u = (Φ + π)/2π,
    /// v = θ/π.
    pub fn to_latlong_map(&self, height: u32) -> IesMap {
        let height = height.max(1);
        self.map_with(height.saturating_mul(2), height, |u, v| {
            let phi = (u * 2.0 - 1.0) * 180.0;
            (v * 180.0, phi)
        })
    }

    fn map_with(&self, width: u32, height: u32, angles: impl Fn(f64, f64) -> (f64, f64)) -> IesMap {
        let peak = self.peak_candela();
        let scale = if peak > 0.0 { 1.0 / peak } else { 0.0 };
        let map = IlluminationMap::from_fn(width.max(1), height.max(1), |uv| {
            let (gamma, c) = angles(f64::from(uv.x), f64::from(uv.y));
            [(self.candela_at(gamma, c) * scale) as f32; 3]
        });
        IesMap { map, peak_candela: peak as f32 }
    }
}

/// Rejects angle counts that would make the parser's arithmetic overflow, before it runs. This follows the parser's
/// own reading of the file: the numbers after the `TILT=` line (and any TILT data), of which the fourth and fifth
/// are the vertical and horizontal angle counts.
fn precheck_counts(text: &str) -> Result<(), String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut i = usize::from(lines.first().is_some_and(|l| l.trim().to_uppercase().starts_with("IES")));
    while i < lines.len() {
        let upper = lines[i].trim().to_uppercase();
        if upper.starts_with("TILT=") || upper.starts_with("TILT ") {
            break;
        }
        i += 1;
    }
    if i >= lines.len() {
        return Err("no TILT= line: not an IES LM-63 file".into());
    }
    let include = lines[i].to_uppercase().contains("INCLUDE");
    i += 1;
    let numbers = |line: &str| line.split_whitespace().filter(|t| t.replace(',', ".").parse::<f64>().is_ok()).count();
    if include {
        if i < lines.len() {
            i += 1; // lamp-to-luminaire geometry
        }
        if let Some(Ok(pairs)) = lines.get(i).map(|l| l.trim().parse::<usize>()) {
            i += 1;
            for _ in 0..2 {
                let mut read = 0;
                while read < pairs && i < lines.len() {
                    read += numbers(lines[i]);
                    i += 1;
                }
            }
        }
    }
    let values: Vec<f64> = lines[i.min(lines.len())..]
        .iter()
        .flat_map(|l| l.split_whitespace())
        .filter_map(|t| t.replace(',', ".").parse::<f64>().ok())
        .collect();
    if values.len() < 13 {
        return Err(format!("expected at least 13 photometric values after TILT, found {}", values.len()));
    }
    let (nv, nh) = (values[3], values[4]);
    for (what, n) in [("vertical", nv), ("horizontal", nh)] {
        if !(n.is_finite() && n >= 1.0 && n <= MAX_ANGLES as f64) {
            return Err(format!("{n} {what} angles: expected 1 to {MAX_ANGLES}"));
        }
    }
    let needed = 13 + nv as usize + nh as usize + nv as usize * nh as usize;
    if values.len() < needed {
        return Err(format!("the table needs {needed} numbers, the file has {}", values.len()));
    }
    Ok(())
}

fn check_angles(what: &str, angles: &[f64], min: f64, max: f64) -> Result<(), String> {
    if let Some(bad) = angles.iter().find(|a| !(a.is_finite() && **a >= min - 1e-6 && **a <= max + 1e-6)) {
        return Err(format!("{what} angle {bad} is outside [{min}, {max}] degrees"));
    }
    if angles.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{what} angles are not increasing"));
    }
    Ok(())
}

fn symmetry_of(h: &[f64]) -> HorizontalSymmetry {
    let near = |a: f64, b: f64| (a - b).abs() < 0.1;
    let (first, last) = (h[0], h[h.len() - 1]);
    if h.len() == 1 {
        HorizontalSymmetry::Rotational
    } else if near(first, 0.0) && near(last, 90.0) {
        HorizontalSymmetry::Quadrant
    } else if near(first, 0.0) && near(last, 180.0) {
        HorizontalSymmetry::Bilateral0To180
    } else if near(first, 90.0) && near(last, 270.0) {
        HorizontalSymmetry::Bilateral90To270
    } else {
        HorizontalSymmetry::Full
    }
}

/// The interval of the sorted `xs` holding `x`, and the position in it, in [0, 1].
fn bracket(xs: &[f64], x: f64) -> (usize, f64) {
    if xs.len() < 2 {
        return (0, 0.0);
    }
    let i = xs.partition_point(|&a| a <= x).saturating_sub(1).min(xs.len() - 2);
    let span = xs[i + 1] - xs[i];
    (i, if span > 0.0 { ((x - xs[i]) / span).clamp(0.0, 1.0) } else { 0.0 })
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use shafts_model::{Light, PointLight, SpotLight};

    /// A downlight: absolute photometry, multiplier 2, peak 600 × 2 = 1200 cd at the nadir.
    pub(crate) const DOWNLIGHT: &str = "IESNA:LM-63-2002
[TEST] shafts unit test
[MANUFAC] shafts
[LUMINAIRE] test downlight
TILT=NONE
1 -1 2.0 7 1 1 2 0.1 0.1 0.0
1.0 1.0 20
0 10 20 30 40 60 90
0
600 550 400 200 50 0 0
";

    /// Four C-planes (full symmetry), brighter towards C = 90°.
    const ASYMMETRIC: &str = "IESNA:LM-63-2002
[TEST] asymmetric
TILT=NONE
1 1000 1.0 3 5 1 2 0.1 0.1 0.0
0.5 1.0 20
0 45 90
0 90 180 270 360
100 100 0
100 300 0
100 100 0
100 50 0
100 100 0
";

    fn direction(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos())
    }

    #[test]
    fn parses_the_table_with_multiplier() {
        let p = IesProfile::parse(DOWNLIGHT).unwrap();
        assert_eq!(p.vertical_degrees().len(), 7);
        assert_eq!(p.symmetry(), HorizontalSymmetry::Rotational);
        assert_eq!(p.peak_candela(), 1200.0);
        assert_eq!(p.candela_at(10.0, 123.0), 1100.0);
        assert_eq!(p.candela_at(15.0, 0.0), 950.0);
        assert_eq!(p.candela_at(120.0, 0.0), 0.0);
        assert_eq!(p.cutoff_degrees(0.1), 30.0);
        // The ballast factor scales too.
        let a = IesProfile::parse(ASYMMETRIC).unwrap();
        assert_eq!(a.peak_candela(), 150.0);
    }

    #[test]
    fn spot_map_keeps_the_absolute_candela() {
        let profile = IesProfile::parse(DOWNLIGHT).unwrap();
        let outer = 35f32.to_radians();
        let ies = profile.to_spot_map(outer, 512);
        assert_eq!(ies.peak_candela, 1200.0);
        assert!(ies.map.max_value() <= 1.0);
        // A spot with a hard cone edge, so that its falloff is 1 inside: intensity × map is the table.
        let light = Light::Spot(SpotLight {
            inner_angle: outer,
            outer_angle: outer,
            intensity: ies.peak_candela,
            ..SpotLight::pointing(Vec3::ZERO, Vec3::NEG_Z, outer)
        });
        for (theta, phi) in [(0.0f32, 0.0f32), (5.0, 30.0), (10.0, 200.0), (20.0, 90.0), (25.0, 300.0), (32.0, 10.0)] {
            let got = light.intensity_towards(direction(theta, phi), Some(&ies.map)).x;
            let want = profile.candela_at(f64::from(theta), f64::from(phi)) as f32;
            assert!((got - want).abs() <= 0.01 * 1200.0, "θ {theta}: {got} cd vs table {want} cd");
        }
        // The peak itself, on the axis.
        let axis = light.intensity_towards(Vec3::NEG_Z, Some(&ies.map)).x;
        assert!((axis - 1200.0).abs() < 0.002 * 1200.0, "{axis}");
    }

    #[test]
    fn latlong_map_keeps_the_absolute_candela_and_the_c_planes() {
        let profile = IesProfile::parse(ASYMMETRIC).unwrap();
        assert_eq!(profile.symmetry(), HorizontalSymmetry::Full);
        let ies = profile.to_latlong_map(256);
        assert_eq!((ies.map.width(), ies.map.height()), (512, 256));
        let light = Light::Point(PointLight { intensity: ies.peak_candela, ..PointLight::default() });
        for (theta, phi) in [(0.0f32, 0.0f32), (45.0, 90.0), (45.0, 270.0), (45.0, 0.0), (30.0, 135.0), (60.0, -90.0)] {
            let got = light.intensity_towards(direction(theta, phi), Some(&ies.map)).x;
            let want = profile.candela_at(f64::from(theta), f64::from(phi)) as f32;
            assert!((got - want).abs() <= 0.01 * 150.0, "θ {theta} Φ {phi}: {got} vs {want}");
        }
        // C = 90° (local +Y) is the bright plane: 300 × 0.5 cd at γ = 45°.
        assert_eq!(profile.candela_at(45.0, 90.0), 150.0);
        assert_eq!(profile.candela_at(45.0, -90.0), 25.0);
    }

    #[test]
    fn symmetries_fold_the_c_angle() {
        let quadrant = DOWNLIGHT.replace(
            "1 -1 2.0 7 1 1 2 0.1 0.1 0.0\n1.0 1.0 20\n0 10 20 30 40 60 90\n0\n600 550 400 200 50 0 0\n",
            "1 -1 1.0 2 2 1 2 0.1 0.1 0.0\n1.0 1.0 20\n0 90\n0 90\n100 10\n100 30\n",
        );
        let p = IesProfile::parse(&quadrant).unwrap();
        assert_eq!(p.symmetry(), HorizontalSymmetry::Quadrant);
        for c in [90.0, 270.0, -90.0] {
            assert_eq!(p.candela_at(90.0, c), 30.0, "C = {c}");
        }
        for c in [0.0, 180.0, 360.0] {
            assert_eq!(p.candela_at(90.0, c), 10.0, "C = {c}");
        }
        assert_eq!(p.candela_at(90.0, 135.0), 20.0);
    }

    #[test]
    fn bad_files_are_errors_not_panics() {
        for (text, expect) in [
            ("", "TILT"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 2 3\n", "13"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 1e30 1 1 2 0 0 0 1 1 1\n", "vertical angles"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 9999 9999 1 2 0 0 0 1 1 1 0 0\n", "the table needs"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 1\n0 10\n0\n5 -1\n", "candela value -1"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 1\n10 0\n0\n5 1\n", "not increasing"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 2 2 0 0 0 1 1 1\n0 10\n0\n5 1\n", "type"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 0 2 1 1 2 0 0 0 1 1 1\n0 10\n0\n5 1\n", "multiplier"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 1\n0 10\n0\n5 1e39\n", "f32 range"),
            ("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1e30 2 1 1 2 0 0 0 1 1 1\n0 10\n0\n5 1e10\n", "f32 range"),
        ] {
            let e = IesProfile::parse(text).unwrap_err();
            assert!(e.contains(expect), "{text:?}: {e}");
        }
        let e = IesProfile::from_bytes(b"\xff\xfe garbage", Path::new("lamp.ies")).unwrap_err();
        assert!(matches!(e, SceneError::Asset { kind: AssetKind::Ies, .. }));
        assert!(e.to_string().contains("lamp.ies"), "{e}");
    }

    #[test]
    fn tilt_include_is_skipped() {
        let tilted = DOWNLIGHT.replace("TILT=NONE\n", "TILT=INCLUDE\n1\n3\n0 45 90\n1.0 0.9 0.8\n");
        assert_eq!(IesProfile::parse(&tilted).unwrap(), IesProfile::parse(DOWNLIGHT).unwrap());
    }
}
