//! `shafts validate`: every problem of a scene and of everything it refers to.

use crate::args::ValidateArgs;
use shafts_scene::LoadOptions;

/// What `validate` found, over all the files it was given.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ValidateReport {
    /// Each error, as printed: `file:line:column, field `path`: message` (position and field where known).
    pub errors: Vec<String>,
    /// Each warning, as printed.
    pub warnings: Vec<String>,
    /// Files checked.
    pub files: usize,
}

impl ValidateReport {
    /// Whether every file loads.
    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Checks each scene with [`shafts_scene::validate_file`], which reads the scene, every glTF file, map and IES
/// profile it refers to, and collects every problem instead of stopping at the first. Prints each error and
/// warning (errors on stdout, one per line, so that the output can be piped into an editor's quickfix list) and a
/// summary line.
pub fn validate(args: &ValidateArgs) -> ValidateReport {
    let mut report = ValidateReport::default();
    let options = LoadOptions::default();
    for path in &args.scenes {
        report.files += 1;
        let found = shafts_scene::validate_file(path, &options);
        for e in &found.errors {
            let line = format!("{e}");
            println!("{line}");
            report.errors.push(line);
        }
        for w in &found.warnings {
            let line = format!("{w}");
            println!("{line}");
            report.warnings.push(line);
        }
        if found.is_ok() {
            println!("{}: ok", path.display());
        }
    }
    println!(
        "{} file(s) checked: {} error(s), {} warning(s)",
        report.files,
        report.errors.len(),
        report.warnings.len()
    );
    report
}
