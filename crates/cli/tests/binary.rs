//! The `shafts` binary itself. The end-to-end tests of its commands are in the workspace's `tests/` crate, which
//! calls the library; a test of the process needs the binary, which only this package's tests can find.

/// The binary measures the sweep in worker processes; the rows they hand back make the same files.
#[test]
fn the_bench_binary_measures_in_worker_processes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_shafts"))
        .args(["bench", "--quick", "--width", "12", "--height", "10", "--frames", "1", "--out"])
        .arg(&out)
        .arg("benchmark")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    let (scene, _) = shafts_scene::embedded::load("benchmark").unwrap();
    let camera = scene.camera.for_image(12, 10);
    let configs = shafts_cli::bench::scene_configs(&scene, &camera, (12, 10), true);
    let autos = configs.iter().filter(|c| c.method == "auto" && !c.defaults).count();
    assert_eq!(autos, shafts_cli::bench::AUTO_TARGETS.len(), "one plan per target after the sweep");
    // The default render settings are a plan too, for the default error target.
    let defaults: Vec<_> = configs.iter().filter(|c| c.defaults).collect();
    assert_eq!(defaults.len(), 1);
    assert_eq!(defaults[0].method, "auto");
    assert_eq!(defaults[0].target, Some(f64::from(shafts_scene::Quality::DEFAULT_ERROR)));
    let mut csv = csv::Reader::from_path(out.join("bench.csv")).unwrap();
    assert_eq!(&csv.headers().unwrap().iter().take(3).collect::<Vec<_>>(), &["scene", "method", "setting"]);
    let records: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), configs.len());
    for (record, config) in records.iter().zip(&configs) {
        assert_eq!(
            &record.iter().take(3).collect::<Vec<_>>(),
            &["benchmark", config.method, &config.label],
            "{record:?}"
        );
    }
    assert!(
        stdout.contains("benchmark: fastest at I_s <= 1%") && stdout.contains("renderer GPU memory at 1920×1080"),
        "{stdout}"
    );
    // Each plan is checked against the reference.
    assert_eq!(stdout.matches("benchmark: auto target").count(), 2 * autos, "{stdout}");
    assert!(stdout.contains("measured") && (stdout.contains("(holds)") || stdout.contains("(does not hold)")));
    assert!(out.join("pareto.png").exists() && out.join("bench.md").exists() && out.join("bench.json").exists());
}
