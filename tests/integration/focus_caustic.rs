//! A focusing caustic with an analytic profile (issue 7's bias test, issue 9's suite scene):
//! six tilted mirror strips (a linear Fresnel concentrator) throw the zenith sun onto the
//! underside of a receiver 1.5 above them, where their bands overlap on a plateau 4.7 times
//! as bright as the sun's normal irradiance with rims the sun's disc blurs. The geometry and
//! its closed form are pmapbench's (`radphoton_tools::bench::concentrator`, derivation in
//! docs/pmapbench.md, "focus"; the closed form is checked there against a brute-force
//! integration over the sun). Through `mkpmap -apc` and `rtrace -I`, the map must hold the
//! reflected flux, its plateau must reach the concentration, and bias compensation
//! (`-ap file min max`) must follow the rims more closely than a fixed bandwidth as wide as
//! its maximum, and the whole profile more closely than any fixed bandwidth. The figures
//! of docs/pmapbench.md ("focus: bias compensation on the rims") come from
//! `print_focus_table` (ignored; run with `--ignored --nocapture`).

use crate::common::{output_text, run_ok};
use radphoton_tools::bench::concentrator::Concentrator;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// Receiver points: profiles across both rims (from 0.04 inside the plateau's edge to 0.02
/// beyond the lit width, 0.004 apart) and the plateau's middle, on rows 0.06 apart (about
/// twice the k = 100 radius: independent estimates) within |y| <= 0.18.
fn profile(c: &Concentrator) -> Vec<[f64; 2]> {
    let (x0, x1) = (c.plateau_half_width() - 0.04, c.lit_half_width() + 0.02);
    let steps = ((x1 - x0) / 0.004).round() as usize;
    let mut v = Vec::new();
    for y in ROWS {
        for side in [-1.0, 1.0] {
            for i in 0..=steps {
                v.push([side * (x0 + (x1 - x0) * i as f64 / steps as f64), y]);
            }
        }
        for i in 0..=10 {
            v.push([-0.06 + 0.012 * i as f64, y]);
        }
    }
    v
}

/// Whether `x` lies on a rim (within 0.01 of the lit part's transition zone).
fn on_rim(c: &Concentrator, x: f64) -> bool {
    let a = x.abs();
    a >= c.plateau_half_width() - 0.01 && a <= c.lit_half_width() + 0.01
}

/// The profiles' rows along y (the strips' ends are 0.3 away).
const ROWS: [f64; 7] = [-0.18, -0.12, -0.06, 0.0, 0.06, 0.12, 0.18];

struct Setup {
    dir: tempfile::TempDir,
    c: Concentrator,
    points: Vec<[f64; 2]>,
}

fn setup(photons: &str, seed: &str) -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let c = Concentrator::standard();
    std::fs::write(dir.path().join("focus.rad"), c.rad()).unwrap();
    let out = run_ok(OCONV, &["focus.rad"], b"", dir.path());
    std::fs::write(dir.path().join("focus.oct"), &out.stdout).unwrap();
    run_ok(
        MKPMAP,
        &[
            "-apr",
            seed,
            "-apc",
            "c.cpm",
            photons,
            "-n",
            "2",
            "focus.oct",
        ],
        b"",
        dir.path(),
    );
    let points = profile(&c);
    Setup { dir, c, points }
}

/// Mean estimate over the plateau's middle (|x| <= 0.06).
fn plateau_mean(s: &Setup, e: &[f64]) -> f64 {
    let middle: Vec<f64> = s
        .points
        .iter()
        .zip(e)
        .filter(|(p, _)| p[0].abs() <= 0.06 + 1e-9)
        .map(|(_, e)| *e)
        .collect();
    assert_eq!(middle.len(), 11 * ROWS.len());
    middle.iter().sum::<f64>() / middle.len() as f64
}

impl Setup {
    /// Irradiance at the receiver's underside (rays from 0.1 below, looking up) with the
    /// extra `rtrace` words `args`.
    fn irradiance(&self, args: &[&str]) -> Vec<f64> {
        let mut all = vec!["-h", "-I", "-ab", "0", "-aa", "0", "-dr", "0"];
        all.extend_from_slice(args);
        all.push("focus.oct");
        let z = self.c.height - 1e-4;
        let input: String = self
            .points
            .iter()
            .map(|p| format!("{} {} {z} 0 0 -1\n", p[0], p[1]))
            .collect();
        let out = run_ok(RTRACE, &all, input.as_bytes(), self.dir.path());
        let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().next()?.parse().ok())
            .collect();
        assert_eq!(v.len(), self.points.len(), "{}", output_text(&out));
        v
    }

    fn caustic(&self, bandwidth: &[&str]) -> Vec<f64> {
        let mut args = vec!["-ap", "c.cpm"];
        args.extend_from_slice(bandwidth);
        self.irradiance(&args)
    }

    /// RMS error against the closed form, in units of the plateau: over the rims and over
    /// the whole profile.
    fn errors(&self, e: &[f64]) -> (f64, f64) {
        let p = self.c.plateau();
        let (mut rim, mut nrim, mut all) = (0.0, 0, 0.0);
        for (q, v) in self.points.iter().zip(e) {
            let d = (v - self.c.caustic(q[0])) / p;
            all += d * d;
            if on_rim(&self.c, q[0]) {
                rim += d * d;
                nrim += 1;
            }
        }
        (
            (rim / nrim as f64).sqrt(),
            (all / self.points.len() as f64).sqrt(),
        )
    }
}

#[test]
fn bias_compensation_follows_the_focusing_caustic() {
    let s = setup("8k", "1");
    // The underside sees no direct sun (it faces the strips; -dr 0: no virtual sources).
    assert!(s.irradiance(&[]).iter().all(|&e| e == 0.0));
    // The caustic map holds what the strips reflect, rho E_n cos(delta) over each strip
    // (every reflected ray lands on the receiver: bench::concentrator's tests). Photons per
    // emitted one are binomial, so the flux is good to 1/sqrt(8k) = 1.1 %; 3 sd plus the
    // RGBE flux rounding (0.39 %): 3.7 %.
    let h = radphoton_storage::PhotonMap::open(
        s.dir.path().join("c.cpm"),
        radphoton_storage::CacheOptions { budget_bytes: 0 },
    )
    .unwrap()
    .header()
    .clone();
    let stored = h.average_flux_grey() * h.photon_count as f64;
    let reflected = s.c.reflected_flux();
    assert!(
        (stored / reflected - 1.0).abs() < 0.037,
        "caustic map flux {stored} vs {reflected}"
    );
    let fixed: Vec<(usize, Vec<f64>)> = [20usize, 50, 100]
        .into_iter()
        .map(|k| (k, s.caustic(&[&k.to_string()])))
        .collect();
    // The focus: the plateau's middle (|x| <= 0.06, 0.07 inside its edge, beyond the
    // k = 100 radius of about 0.027 there) reaches the concentration sum cos(2 delta_j)
    // rho E_n. Each estimate has relative sd 1/sqrt(99) = 10 %; the middle sensors' discs
    // overlap (0.012 apart along x), so count 2 independent discs per row, 14 in all: 2.7 %
    // standard error; with the map's flux noise (1.1 %) and rounding (0.39 %), 3 combined
    // sd + 0.39 % = 9.1 %.
    let plateau = s.c.plateau();
    let mean = plateau_mean(&s, &fixed[2].1);
    assert!(
        (mean / plateau - 1.0).abs() < 0.091,
        "plateau {mean} vs {plateau} ({} x the sun's normal irradiance)",
        plateau / s.c.sun_normal_irradiance()
    );
    // Beyond the lit width (0.019 out and more) the fixed estimates fall towards the dark:
    // a k = 20 disc there must reach back over the lit edge and spreads the photons it
    // finds over its whole area (measured 6.1-6.9 % of the plateau, seeds 1-8; allow 10 %).
    for (p, e) in s.points.iter().zip(&fixed[0].1) {
        if p[0].abs() >= s.c.lit_half_width() + 0.019 {
            assert!(*e < 0.1 * plateau, "{p:?}: {e} beyond the lit width");
        }
    }
    let comp = s.caustic(&["10", "100"]);
    let (rim_c, all_c) = s.errors(&comp);
    let (rim_100, _) = s.errors(&fixed[2].1);
    // The claims, over seeds 1-8 (docs/pmapbench.md): compensation between 10 and 100
    // photons follows the rims better than the fixed estimate at its maximum (rim RMS error
    // 0.78-0.83 of it, mean 0.80, sd 0.015), and the whole profile better than every fixed
    // bandwidth (0.80-0.88 of the best, mean 0.85, sd 0.03). The bounds, 0.9 and 0.95, sit
    // over 3 sd above the means.
    let profiles: Vec<(usize, f64)> = fixed.iter().map(|(k, e)| (*k, s.errors(e).1)).collect();
    crate::common::assert_compensation_wins((rim_c, all_c), rim_100, &profiles);
}

/// The table of docs/pmapbench.md: RMS error of the rims and of the whole profile against
/// bandwidth, fixed and compensated, over four seeds.
#[test]
#[ignore]
fn print_focus_table() {
    let runs = crate::common::CAUSTIC_TABLE_RUNS;
    let seeds = ["1", "2", "3", "4", "5", "6", "7", "8"];
    let mut sums = vec![(0.0, 0.0); runs.len()];
    for seed in seeds {
        let s = setup("8k", seed);
        let e100 = s.caustic(&["100"]);
        let beyond = s
            .points
            .iter()
            .zip(s.caustic(&["20"]))
            .filter(|(p, _)| p[0].abs() >= s.c.lit_half_width() + 0.019)
            .map(|(_, e)| e)
            .fold(0.0, f64::max);
        println!(
            "seed {seed}: plateau (k = 100) {:+.2} %, brightest beyond the rim (k = 20) {:.2} %",
            100.0 * (plateau_mean(&s, &e100) / s.c.plateau() - 1.0),
            100.0 * beyond / s.c.plateau()
        );
        for (i, (_, bw)) in runs.iter().enumerate() {
            let (r, a) = s.errors(&s.caustic(bw));
            println!("seed {seed} {}: rim {r:.4} profile {a:.4}", runs[i].0);
            sums[i].0 += r / seeds.len() as f64;
            sums[i].1 += a / seeds.len() as f64;
        }
    }
    crate::common::print_caustic_table(&runs, &sums);
}
