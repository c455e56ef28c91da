//! Helpers shared by the integration tests.

use std::path::PathBuf;
use std::process::{Command, Output};

/// The repository root (where `examples/` and `tests/scenes/` live).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `shared/` folder laid beside this checkout (or beside one of its parent folders, as
/// for git worktrees), if there is one.
#[allow(dead_code)]
pub fn shared_dir() -> Option<PathBuf> {
    let root = repo_root().canonicalize().ok()?;
    root.ancestors()
        .skip(1)
        .map(|a| a.join("shared"))
        .find(|s| s.join("peer").is_dir())
}

/// The peer suite of RADIANCE test scenes, if `shared/` is at hand.
#[allow(dead_code)]
pub fn peer_dir() -> Option<PathBuf> {
    let p = shared_dir()?.join("peer/radiance-test-renders");
    p.is_dir().then_some(p)
}

/// Runs one of our programs with arguments, in `dir`.
#[allow(dead_code)]
pub fn run_tool(exe: &str, args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(exe)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {exe}: {e}"))
}

/// Runs one of our programs in `dir` with `input` on its standard input (fed from a thread,
/// so a program that writes before it has read everything cannot deadlock).
#[allow(dead_code)]
pub fn run_tool_with_input(
    exe: &str,
    args: &[&str],
    input: &[u8],
    dir: &std::path::Path,
) -> Output {
    use std::io::Write;
    use std::process::Stdio;
    let mut child = Command::new(exe)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {exe}: {e}"));
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    let feeder = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    out
}

/// Writes `scene` as scene.rad into a new temporary folder and compiles it to scene.oct with
/// our oconv; returns the folder (kept alive by the caller) and the octree's path.
#[allow(dead_code)]
pub fn scene_octree(scene: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.rad"), scene).unwrap();
    let out = run_tool(env!("CARGO_BIN_EXE_oconv"), &["scene.rad"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let oct = dir.path().join("scene.oct");
    std::fs::write(&oct, &out.stdout).unwrap();
    (dir, oct)
}

/// An inward-facing axis-aligned cube `[0, s]^3` of material `m` (genbox -i).
pub fn inward_box(m: &str, s: f64) -> String {
    let faces = [
        // floor (normal +z), ceiling (-z), walls.
        [[0.0, 0.0, 0.0], [s, 0.0, 0.0], [s, s, 0.0], [0.0, s, 0.0]],
        [[0.0, 0.0, s], [0.0, s, s], [s, s, s], [s, 0.0, s]],
        [[0.0, 0.0, 0.0], [0.0, s, 0.0], [0.0, s, s], [0.0, 0.0, s]],
        [[s, 0.0, 0.0], [s, 0.0, s], [s, s, s], [s, s, 0.0]],
        [[0.0, 0.0, 0.0], [0.0, 0.0, s], [s, 0.0, s], [s, 0.0, 0.0]],
        [[0.0, s, 0.0], [s, s, 0.0], [s, s, s], [0.0, s, s]],
    ];
    let mut out = String::new();
    for (i, f) in faces.iter().enumerate() {
        out += &format!("{m} polygon face{i}\n0\n0\n12");
        for v in f {
            out += &format!(" {} {} {}", v[0], v[1], v[2]);
        }
        out += "\n";
    }
    out
}

/// A program's standard output and standard error, for assertion messages.
pub fn output_text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

/// [`run_tool_with_input`] for a run that must succeed: a failure panics with what the
/// program printed.
pub fn run_ok(exe: &str, args: &[&str], input: &[u8], dir: &std::path::Path) -> Output {
    let out = run_tool_with_input(exe, args, input, dir);
    assert!(
        out.status.success(),
        "{exe} {args:?}: {}",
        output_text(&out)
    );
    out
}

/// The numbers of a program's ASCII output (rtrace's values), one vector per non-empty line.
pub fn numbers(out: &Output) -> Vec<Vec<f64>> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect()
}

/// The first three numbers of every output line: rtrace's colour values.
pub fn rgb_values(out: &Output) -> Vec<[f64; 3]> {
    numbers(out).iter().map(|v| [v[0], v[1], v[2]]).collect()
}

/// The bandwidths the analytic caustic tests' printed tables compare (label, `-ap` bandwidth
/// arguments after the map): fixed k, then bias compensation between a minimum and maximum.
pub const CAUSTIC_TABLE_RUNS: [(&str, &[&str]); 8] = [
    ("fixed 10", &["10"]),
    ("fixed 20", &["20"]),
    ("fixed 50", &["50"]),
    ("fixed 100", &["100"]),
    ("fixed 200", &["200"]),
    ("compensated 10..100", &["10", "100"]),
    ("compensated 20..200", &["20", "200"]),
    ("compensated 10..400", &["10", "400"]),
];

/// Prints the markdown table of docs/gather-bias.md and docs/pmapbench.md: the mean rim and
/// whole-profile RMS errors (`sums`, fractions) of each run.
pub fn print_caustic_table(runs: &[(&str, &[&str])], sums: &[(f64, f64)]) {
    println!("| -ap c.cpm ... | rim RMS error | profile RMS error |");
    println!("|---|---|---|");
    for ((label, _), (r, a)) in runs.iter().zip(sums) {
        println!("| {label} | {:.1} % | {:.1} % |", 100.0 * r, 100.0 * a);
    }
}

/// The analytic caustic tests' two claims, with the bounds their call sites derive: bias
/// compensation's `(rim, profile)` RMS errors against a fixed estimate's, the rim below 0.9
/// of the fixed estimate at the compensation's maximum bandwidth (`rim_at_max`) and the
/// whole profile below 0.95 of every fixed bandwidth's (`(k, profile error)` each).
pub fn assert_compensation_wins(compensated: (f64, f64), rim_at_max: f64, fixed: &[(usize, f64)]) {
    let (rim, profile) = compensated;
    assert!(
        rim < 0.9 * rim_at_max,
        "rim: compensated {rim} vs fixed at the maximum {rim_at_max}"
    );
    for (k, all) in fixed {
        assert!(
            profile < 0.95 * all,
            "profile: compensated {profile} vs fixed {k} {all}"
        );
    }
}

/// rtrace `-h OPTS scene.oct` in `dir` (where [`scene_octree`] put the octree) on `rays`; it
/// must succeed.
pub fn rtrace_scene(dir: &std::path::Path, opts: &[&str], rays: &str) -> Output {
    let mut args = vec!["-h"];
    args.extend_from_slice(opts);
    args.push("scene.oct");
    run_ok(env!("CARGO_BIN_EXE_rtrace"), &args, rays.as_bytes(), dir)
}
