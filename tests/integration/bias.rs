//! mkpmap -appb / -appt end to end: the options reach the precomputation, the report
//! carries the bias compensation statistics (manual 5.3), bad thresholds are refused.

use crate::common::output_text;
use radphoton_storage::{CacheOptions, MapKind, PhotonMap};
use std::path::Path;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

/// A closed grey unit cube lit by a small downward lamp under the ceiling.
const SCENE: &str = "void plastic grey 0 0 5 .5 .5 .5 0 0
void light lamp 0 0 3 1000 1000 1000
grey polygon f0 0 0 12 0 0 0 0 1 0 1 1 0 1 0 0
grey polygon f1 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1
grey polygon f2 0 0 12 0 0 0 1 0 0 1 0 1 0 0 1
grey polygon f3 0 0 12 0 1 0 0 1 1 1 1 1 1 1 0
grey polygon f4 0 0 12 0 0 0 0 0 1 0 1 1 0 1 0
grey polygon f5 0 0 12 1 0 0 1 1 0 1 1 1 1 0 1
lamp polygon l 0 0 12 .495 .495 .99 .495 .505 .99 .505 .505 .99 .505 .495 .99
";

fn octree(dir: &Path) {
    std::fs::write(dir.join("box.rad"), SCENE).unwrap();
    let out = crate::common::run_tool(OCONV, &["box.rad"], dir);
    assert!(out.status.success(), "oconv: {}", output_text(&out));
    std::fs::write(dir.join("box.oct"), &out.stdout).unwrap();
}

#[test]
fn appb_reports_bias_statistics_and_appt_short_gathers() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path());
    let args = [
        "-apP", "0.2", "-appb", "p.gpm", "5k", "10", "100", "-appt", "1000", "box.oct",
    ];
    let out = crate::common::run_tool(MKPMAP, &args, dir.path());
    let log = output_text(&out);
    assert!(out.status.success(), "{log}");
    let map = PhotonMap::open(dir.path().join("p.gpm"), CacheOptions { budget_bytes: 0 }).unwrap();
    assert_eq!(map.header().kind, MapKind::PrecomputedGlobal);
    assert!(!map.is_empty());
    // Bandwidths within 10..100 (a short gather may use fewer), then the error figures.
    let line = log
        .lines()
        .find(|l| l.contains("global photons/estimate"))
        .unwrap_or_else(|| panic!("no bias statistics in: {log}"));
    assert!(line.contains("% error"), "{line}");
    // The box's walls get ~0.05 W/m^2 of indirect light, far below -appt 1000, so every
    // gather is short.
    assert!(log.contains("within the -appt reach"), "{log}");
}

#[test]
fn appt_rejects_negative_thresholds() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path());
    let args = ["-appt", "-1", "-app", "p.gpm", "1k", "20", "box.oct"];
    let out = crate::common::run_tool(MKPMAP, &args, dir.path());
    assert!(!out.status.success());
    assert!(output_text(&out).contains("-appt"), "{}", output_text(&out));
    assert!(!dir.path().join("p.gpm").exists());
}
