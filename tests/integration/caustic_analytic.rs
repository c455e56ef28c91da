//! An analytic caustic (issue 7): a plane mirror throws a disc sun onto a grey ground, and
//! the rim of the reflected patch has a known profile. Through `mkpmap -apc` and `rtrace
//! -I`, bias compensation (`-ap file min max`) must follow that rim more closely than a
//! fixed bandwidth as wide as its maximum, and over the whole profile (rim and plateau)
//! beat every fixed bandwidth. The figures in docs/gather-bias.md ("The analytic caustic") come from
//! `print_caustic_table` (ignored; run with `--ignored --nocapture`).
//!
//! Geometry (metres). The sun (angular diameter 2 degrees) shines at 30 degrees elevation
//! travelling +x. A vertical mirror at x = 0 (facing -x, y in [-0.5, 0.5], z in [0.5, 1])
//! sends it down at 30 degrees again, onto the ground z = 0, where the patch lies at x in
//! [-sqrt(3), -sqrt(3)/2], |y| <= 0.5; the mirror's own shadow falls at x > 0.87, off the
//! ground. A ground point (x, y) sees the mirror along the reflected ray at distance
//! `l = 2 |x| / sqrt(3)` (its height z = |x|/sqrt(3) over sin 30); the mirror's side edge
//! y = 0.5 cuts the sun's disc at the angle `u = (0.5 - |y|) / l`, so the caustic there is
//! `rho_mirror E_d F(u / alpha)`, with E_d the sun's direct irradiance on the ground (the
//! reflected sun arrives at the same elevation), alpha the sun's angular radius and F the
//! fraction of a disc on one side of a chord: `F(t) = 1/2 + (t sqrt(1-t^2) + asin t)/pi`.

use crate::common::{output_text, run_ok};
use std::f64::consts::PI;
use std::path::Path;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// The mirror's reflectance and the sun's angular radius (radians).
const MIRROR: f64 = 0.9;
const ALPHA: f64 = PI / 180.0;

fn scene(dir: &Path) {
    let s = format!(
        "void light sunlum\n0\n0\n3 1000 1000 1000\n\
         sunlum source sun\n0\n0\n4 -0.8660254 0 0.5 {}\n\
         void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
         grey polygon ground\n0\n0\n12 -2.2 -1 0 0.3 -1 0 0.3 1 0 -2.2 1 0\n\
         void mirror glass\n0\n0\n3 {MIRROR} {MIRROR} {MIRROR}\n\
         glass polygon mirror\n0\n0\n12 0 -.5 .5 0 -.5 1 0 .5 1 0 .5 .5\n",
        2.0 * ALPHA.to_degrees()
    );
    std::fs::write(dir.join("caustic.rad"), s).unwrap();
    let out = run_ok(OCONV, &["caustic.rad"], b"", dir);
    std::fs::write(dir.join("caustic.oct"), &out.stdout).unwrap();
}

/// The fraction of a unit disc with coordinate below `t`.
fn disc_fraction(t: f64) -> f64 {
    let t = t.clamp(-1.0, 1.0);
    0.5 + (t * (1.0 - t * t).sqrt() + t.asin()) / PI
}

/// Sensor positions: profiles across both side edges of the patch at three distances from
/// the mirror, 41 sensors 0.005 apart centred on each edge (the rim is 2 l alpha = 0.04 to
/// 0.06 wide), facing up.
fn profile() -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for x in [-1.1, -1.3, -1.5] {
        for side in [-1.0, 1.0] {
            for i in 0..41 {
                v.push([x, side * (0.4 + 0.005 * i as f64)]);
            }
        }
    }
    v
}

/// The caustic's share of `E_d` at ground point `p`.
fn truth(p: [f64; 2]) -> f64 {
    let l = 2.0 * p[0].abs() / 3f64.sqrt();
    MIRROR * disc_fraction((0.5 - p[1].abs()) / l / ALPHA)
}

fn input(points: &[[f64; 2]]) -> String {
    points
        .iter()
        .map(|p| format!("{} {} 0.0001 0 0 1\n", p[0], p[1]))
        .collect()
}

fn irradiance(dir: &Path, args: &[&str], points: &[[f64; 2]]) -> Vec<f64> {
    let mut all = vec!["-h", "-I", "-ab", "0", "-aa", "0"];
    all.extend_from_slice(args);
    all.push("caustic.oct");
    let out = run_ok(RTRACE, &all, input(points).as_bytes(), dir);
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    assert_eq!(v.len(), points.len(), "{}", output_text(&out));
    v
}

/// One caustic map and the direct irradiance E_d (no maps, no virtual sources).
struct Setup {
    dir: tempfile::TempDir,
    points: Vec<[f64; 2]>,
    direct: Vec<f64>,
}

fn setup(photons: &str, seed: &str) -> Setup {
    let dir = tempfile::tempdir().unwrap();
    scene(dir.path());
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
            "caustic.oct",
        ],
        b"",
        dir.path(),
    );
    let points = profile();
    let direct = irradiance(dir.path(), &["-dr", "0"], &points);
    Setup {
        dir,
        points,
        direct,
    }
}

impl Setup {
    /// The caustic's share of E_d at each sensor from the map with `-ap` `bandwidth` words.
    fn caustic(&self, bandwidth: &[&str]) -> Vec<f64> {
        let mut args = vec!["-ap", "c.cpm"];
        args.extend_from_slice(bandwidth);
        let with = irradiance(self.dir.path(), &args, &self.points);
        with.iter()
            .zip(&self.direct)
            .map(|(w, d)| (w - d) / d)
            .collect()
    }

    /// RMS error against the analytic profile, in units of the plateau (MIRROR): over the
    /// rim (sensors within 0.05 of the edge) and over the whole profile.
    fn errors(&self, c: &[f64]) -> (f64, f64) {
        let (mut rim, mut nrim, mut all) = (0.0, 0, 0.0);
        for (p, e) in self.points.iter().zip(c) {
            let d = (e - truth(*p)) / MIRROR;
            all += d * d;
            if (p[1].abs() - 0.5).abs() <= 0.05 {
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
fn bias_compensation_follows_the_analytic_caustic_rim() {
    let s = setup("8k", "1");
    // The direct part alone is the sun's: E_d = L Omega sin 30 deg for every sensor (all
    // see the whole disc), within the disc's cos spread (alpha^2/8 = 4e-5) and rounding.
    let omega = 2.0 * PI * (1.0 - ALPHA.cos());
    let e_d = 1000.0 * omega * 0.5;
    for d in &s.direct {
        assert!((d / e_d - 1.0).abs() < 1e-3, "direct {d} vs {e_d}");
    }
    // The caustic map holds what the mirror reflects: MIRROR x L Omega over the mirror's
    // 0.5 m^2 seen at 30 degrees from its normal (every reflected ray lands on the ground).
    // Binomial noise over ~8k photons (1.1 %) and the RGBE flux rounding (0.39 %): 3 sd +
    // 0.39 % = 3.7 %.
    let h = radphoton_storage::PhotonMap::open(
        s.dir.path().join("c.cpm"),
        radphoton_storage::CacheOptions { budget_bytes: 0 },
    )
    .unwrap()
    .header()
    .clone();
    let stored = h.average_flux_grey() * h.photon_count as f64;
    let reflected = MIRROR * 1000.0 * omega * 0.5 * (PI / 6.0).cos();
    assert!(
        (stored / reflected - 1.0).abs() < 0.037,
        "caustic map flux {stored} vs {reflected}"
    );
    let fixed: Vec<(usize, Vec<f64>)> = [20usize, 50, 100]
        .into_iter()
        .map(|k| (k, s.caustic(&[&k.to_string()])))
        .collect();
    let comp = s.caustic(&["10", "100"]);
    let (rim_c, all_c) = s.errors(&comp);
    // The plateau (sensors 0.05 or more inside the rim) carries the mirror's share, within
    // the bandwidth-100 estimate's noise: relative sd 1/sqrt(99) = 10 % each, 3 x 2 x 11
    // sensors whose discs (radius 0.05) overlap, so take 12 independent ones: 2.9 %
    // standard error; plus the map's flux noise, binomial over 8k photons (1.1 %) and the
    // RGBE flux rounding (0.39 %): 3 combined sd + 0.39 % = 9.7 %.
    let inner: Vec<f64> = s
        .points
        .iter()
        .zip(&fixed[2].1)
        .filter(|(p, _)| p[1].abs() <= 0.45)
        .map(|(_, e)| *e)
        .collect();
    let plateau = inner.iter().sum::<f64>() / inner.len() as f64;
    assert!(
        (plateau / MIRROR - 1.0).abs() < 0.097,
        "plateau {plateau} vs {MIRROR}"
    );
    // The claims, with seeds 1-4 measured (docs/gather-bias.md): compensation between 10
    // and 100 photons follows the rim better than the fixed estimate at its maximum (rim
    // RMS error 0.78-0.84 of it), and over the whole profile it beats every fixed bandwidth
    // (0.73-0.87 of the best, 50). The bounds, 0.9 and 0.95, keep a margin for one seed.
    let (rim_100, _) = s.errors(&fixed[2].1);
    let profiles: Vec<(usize, f64)> = fixed.iter().map(|(k, e)| (*k, s.errors(e).1)).collect();
    crate::common::assert_compensation_wins((rim_c, all_c), rim_100, &profiles);
}

/// The table of docs/gather-bias.md: RMS error of the rim and of the whole profile against
/// bandwidth, fixed and compensated, over four seeds.
#[test]
#[ignore]
fn print_caustic_table() {
    let runs = crate::common::CAUSTIC_TABLE_RUNS;
    let seeds = ["1", "2", "3", "4"];
    let mut sums = vec![(0.0, 0.0); runs.len()];
    for seed in seeds {
        let s = setup("8k", seed);
        for (i, (_, bw)) in runs.iter().enumerate() {
            let (r, a) = s.errors(&s.caustic(bw));
            println!("seed {seed} {}: rim {r:.3} profile {a:.3}", runs[i].0);
            sums[i].0 += r / seeds.len() as f64;
            sums[i].1 += a / seeds.len() as f64;
        }
    }
    crate::common::print_caustic_table(&runs, &sums);
}
