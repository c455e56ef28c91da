//! The CI subset of the speed/accuracy harness: `pmapbench --quick --check` runs the suite's
//! scenes through oconv, mkpmap, pmaptool, pmapinfo and rtrace and fails when an error bound
//! of docs/pmapbench.md is broken (bounds on errors only, never on times).

use crate::common::run_tool;

#[test]
fn quick_sweep_holds_the_documented_error_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let work = dir.path().join("work");
    let out_s = out.to_str().unwrap();
    let work_s = work.to_str().unwrap();
    let r = run_tool(
        env!("CARGO_BIN_EXE_pmapbench"),
        &["--quick", "--check", "--out", out_s, "--work", work_s],
        dir.path(),
    );
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        r.status.success(),
        "pmapbench --quick --check failed:\n{stderr}"
    );
    assert!(stderr.contains("every error bound holds"), "{stderr}");
    let csv = std::fs::read_to_string(out.join("pmapbench.csv")).unwrap();
    for scene in [
        "furnace30",
        "furnace50",
        "furnace80",
        "plane",
        "mirror",
        "focus",
        "medium",
    ] {
        assert!(
            csv.lines()
                .any(|l| l.starts_with(&format!("{scene},photons,"))),
            "no photon-count row for {scene}:\n{csv}"
        );
    }
    // Every map-building row measured a map.
    for line in csv.lines().skip(1).filter(|l| !l.contains(",classic,")) {
        let fields: Vec<&str> = line.split(',').collect();
        let photons: f64 = fields[4].parse().unwrap();
        assert!(photons > 0.0, "{line}");
    }
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("### `photons`"), "{md}");
    assert!(out.join("photons-map.svg").is_file());
}

#[test]
fn a_missing_program_folder_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = run_tool(
        env!("CARGO_BIN_EXE_pmapbench"),
        &["--quick", "--bin-dir", "no/such/folder", "--out", "o"],
        dir.path(),
    );
    assert!(!r.status.success());
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("not found"), "{stderr}");
}
