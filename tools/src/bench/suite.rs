//! The scenes of the speed/accuracy suite and their analytic answers.
//!
//! Every scene is generated as RADIANCE scene text (so the suite needs no stored files) with
//! a set of sensor points whose irradiance is known in closed form, and the total flux its
//! photon map must hold. The derivations are in docs/pmapbench.md ("The suite"); the formulas
//! here follow them term by term.
//!
//! Conventions: a `light` sphere of radius `r` and radiance `L` emits `Phi = 4 pi^2 r^2 L`
//! (`pi L` exitance over `4 pi r^2`), and a surface point at distance `d` from its centre
//! that sees all of it at incidence angle `theta` receives `E = pi L (r/d)^2 cos(theta)`
//! exactly (a Lambertian sphere acts as a point of intensity `pi r^2 L` for any receiver that
//! sees it whole).

use super::concentrator::Concentrator;
use std::f64::consts::PI;

/// Which photon map a scene exercises, named by its `mkpmap` option.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapOption {
    /// `-apg`: global photons (indirect diffuse).
    Global,
    /// `-apc`: caustic photons (last bounce specular).
    Caustic,
    /// `-apd`: direct photons (first hits).
    Direct,
    /// `-apv`: volume photons (in-scattering in a medium).
    Volume,
}

impl MapOption {
    pub fn flag(self) -> &'static str {
        match self {
            MapOption::Global => "-apg",
            MapOption::Caustic => "-apc",
            MapOption::Direct => "-apd",
            MapOption::Volume => "-apv",
        }
    }
}

/// One sensor: an `rtrace -i` ray (irradiance at the surface it hits, as RADIANCE's `-i`:
/// photon estimates are surface bound) and the answer at that surface point.
#[derive(Debug, Clone, Copy)]
pub struct Sensor {
    pub origin: [f64; 3],
    pub dir: [f64; 3],
    /// The irradiance a converged render reports (W/m^2, every channel).
    pub total: f64,
    /// The part of `total` the photon map supplies; errors are relative to it, so that an
    /// exact direct calculation added on top does not dilute the map's error.
    pub component: f64,
}

/// A Classic-renderer check (no photon map): `rtrace -I` options and the answers they
/// converge to (e.g. the furnace truncated after `-ab` bounces).
#[derive(Debug, Clone)]
pub struct ClassicCheck {
    pub options: Vec<String>,
    /// Whether the error bound of docs/pmapbench.md applies (`false`: a known discrepancy,
    /// reported in the tables but not failing the check).
    pub bounded: bool,
    /// Expected irradiance per sensor, and the part the ambient calculation supplies.
    pub expected: Vec<(f64, f64)>,
}

/// A scene of the suite.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Short name (file names, CSV).
    pub name: String,
    /// One line for the tables.
    pub title: String,
    pub rad: String,
    pub sensors: Vec<Sensor>,
    pub map: MapOption,
    /// Total flux (W, per channel) the map's photons must carry.
    pub map_flux: f64,
    /// The indirect irradiance of the surfaces a precomputed global map covers, when it is
    /// uniform (the furnace wall: `E0 rho' / (1 - rho')`).
    pub wall_irradiance: Option<f64>,
    /// `rtrace` options that make the map's estimate reach the sensors (e.g. `-ab -1` to
    /// look global photons up at the sensor itself).
    pub gather_options: Vec<String>,
    pub classic: Vec<ClassicCheck>,
}

/// Radiance of every light of the suite (W/sr/m^2); the answers scale with it.
const LAMP_RADIANCE: f64 = 100.0;

fn lamp(name: &str, centre: [f64; 3], radius: f64) -> String {
    format!(
        "void light {name}_mat\n0\n0\n3 {L} {L} {L}\n\n{name}_mat sphere {name}\n0\n0\n4 {} {} {} {radius}\n\n",
        centre[0],
        centre[1],
        centre[2],
        L = LAMP_RADIANCE
    )
}

fn plastic(name: &str, rho: f64) -> String {
    format!("void plastic {name}\n0\n0\n5 {rho} {rho} {rho} 0 0\n\n")
}

/// Flux of a `light` sphere of radius `r` (per channel).
pub fn sphere_flux(r: f64) -> f64 {
    4.0 * PI * PI * r * r * LAMP_RADIANCE
}

/// Irradiance from a fully visible light sphere of radius `r` at distance `d`, incidence
/// cosine `cos`.
pub fn sphere_irradiance(r: f64, d: f64, cos: f64) -> f64 {
    PI * LAMP_RADIANCE * (r / d).powi(2) * cos
}

/// Solid angle of a `2a x 2b` rectangle seen from distance `d` on its axis.
pub fn rectangle_solid_angle(a: f64, b: f64, d: f64) -> f64 {
    4.0 * (a * b / ((a * a + d * d) * (b * b + d * d)).sqrt()).asin()
}

/// `n` points spread evenly over the annulus `r0 <= |p| <= r1` of the plane (a sunflower
/// spiral), deterministic.
fn sunflower(n: usize, r0: f64, r1: f64) -> Vec<[f64; 2]> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let t = (i as f64 + 0.5) / n as f64;
            let rho = (r0 * r0 + (r1 * r1 - r0 * r0) * t).sqrt();
            let phi = golden * i as f64;
            [rho * phi.cos(), rho * phi.sin()]
        })
        .collect()
}

/// `n` points spread evenly over the unit sphere (a Fibonacci lattice), deterministic.
fn fibonacci_sphere(n: usize) -> Vec<[f64; 3]> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let s = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            [s * phi.cos(), s * phi.sin(), z]
        })
        .collect()
}

/// Closed diffuse sphere of radius `R = 1` and reflectance `rho`, lit by a light sphere of
/// radius `r` at its centre; sensor rays from half way out hit the wall.
///
/// With `s = (r/R)^2` the fraction of a wall point's diffuse exitance the lamp intercepts
/// (and absorbs) and `rho' = rho (1 - s)`, the wall receives `E0 = pi L (r/R)^2` directly and
/// `E0 rho' / (1 - rho')` indirectly: every bounce spreads uniformly over a sphere, so bounce
/// `k` adds `E0 rho'^k`. Truncated after `N` bounces (Classic `-ab N`) the indirect part is
/// `E0 sum_{k=1..N} rho'^k`.
pub fn furnace(rho: f64, sensor_count: usize) -> Scene {
    let (big, r) = (1.0, 0.01);
    let s = (r / big) * (r / big);
    let rho_eff = rho * (1.0 - s);
    let e0 = sphere_irradiance(r, big, 1.0);
    let indirect_after = |bounces: Option<u32>| -> f64 {
        match bounces {
            None => e0 * rho_eff / (1.0 - rho_eff),
            Some(n) => (1..=n).map(|k| e0 * rho_eff.powi(k as i32)).sum(),
        }
    };
    let indirect = indirect_after(None);
    let sensors: Vec<Sensor> = fibonacci_sphere(sensor_count)
        .into_iter()
        .map(|p| Sensor {
            origin: [p[0] * 0.5 * big, p[1] * 0.5 * big, p[2] * 0.5 * big],
            dir: p,
            total: e0 + indirect,
            component: indirect,
        })
        .collect();
    // -ab 2 -ad 256 with the default -dt 0.03 read 1 + rho instead of 1 + rho + rho^2 until
    // the direct calculation tested at least one source per hit (fixed 2026-12-14); it is
    // bounded now like the rest. At -ad 32 (27 strata) a sensor whose hemisphere holds the
    // lamp is off by up to one stratum's share, 3.7 %, with or without -as: the check's
    // largest-error bound allows that share (`classic_max`).
    let classic = [
        ("-ab 1 -ad 256", true),
        ("-ab 2 -ad 32 -as 0", true),
        ("-ab 2 -ad 256 -dt 0", true),
        ("-ab 2 -ad 256", true),
    ]
    .iter()
    .map(|&(opts, bounded)| {
        let ab = if opts.starts_with("-ab 1") { 1 } else { 2 };
        let ind = indirect_after(Some(ab));
        ClassicCheck {
            options: words(&format!("{opts} -aa 0 -lw 1e-6")),
            bounded,
            expected: vec![(e0 + ind, ind); sensors.len()],
        }
    })
    .collect();
    let mut rad = plastic("wall", rho);
    rad += "wall bubble shell\n0\n0\n4 0 0 0 1\n\n";
    rad += &lamp("lamp", [0.0, 0.0, 0.0], r);
    Scene {
        name: format!("furnace{:02}", (rho * 100.0).round() as u32),
        title: format!("furnace sphere, rho = {rho}"),
        rad,
        sensors,
        map: MapOption::Global,
        // Photons land on the wall after 1, 2, ... bounces; the lamp absorbs the rest.
        map_flux: sphere_flux(r) * rho_eff / (1.0 - rho_eff),
        wall_irradiance: Some(indirect),
        gather_options: words("-ab -1"),
        classic,
    }
}

/// A large diffuse square (half size `A`) at z = 0 under a light sphere at height `h`:
/// `E(x) = pi L r^2 h / d^3` (inverse square and cosine law, `E = I cos / d^2` with
/// `I = pi L r^2`), measured through the direct photon map (`-apd`), which replaces the
/// direct calculation when rendering (crate docs of `radphoton::gather::direct`).
pub fn plane(sensor_count: usize) -> Scene {
    let (half, r, h): (f64, f64, f64) = (100.0, 0.05, 1.0);
    // Sensors within 1.5 of the lamp's foot: farther out the density falls so fast that a
    // 2k-photon map's estimates reach over a metre, where the curvature of E biases them
    // by +9 % (docs/pmapbench.md, "plane"); within 1.5 that spatial bias stays near 1 %.
    let sensors = sunflower(sensor_count, 0.0, 1.5)
        .into_iter()
        .map(|[x, y]| {
            let d = (x * x + y * y + h * h).sqrt();
            let e = sphere_irradiance(r, d, h / d);
            Sensor {
                origin: [x, y, 0.5],
                dir: [0.0, 0.0, -1.0],
                total: e,
                component: e,
            }
        })
        .collect::<Vec<_>>();
    let expected = sensors.iter().map(|s| (s.total, s.total)).collect();
    let mut rad = plastic("ground", 0.5);
    rad += &format!(
        "ground polygon floor\n0\n0\n12 {m} {m} 0 {p} {m} 0 {p} {p} 0 {m} {p} 0\n\n",
        m = -half,
        p = half
    );
    rad += &lamp("lamp", [0.0, 0.0, h], r);
    Scene {
        name: "plane".into(),
        title: "point source over an infinite plane".into(),
        rad,
        sensors,
        map: MapOption::Direct,
        wall_irradiance: None,
        // The square catches the lower half-space's share within its solid angle.
        map_flux: sphere_flux(r) * rectangle_solid_angle(half, half, h) / (4.0 * PI),
        gather_options: words("-ab 0"),
        classic: vec![ClassicCheck {
            options: words("-ab 0"),
            bounded: true,
            expected,
        }],
    }
}

/// A caustic: a horizontal mirror (2 x 2, reflectance `rho_m`, at height `H`, facing down)
/// above a light sphere at height `h` over a nearly black floor. The mirror's caustic on the
/// floor is the light of the lamp's image at height `2H - h`, seen through the mirror:
/// `E_c(x) = rho_m pi L r^2 (2H - h) / d'^3`. Sensors stay inside the mirror's footprint and
/// outside the lamp's own shadow in it; the floor's reflectance (1e-3) keeps the
/// floor-mirror-floor caustic below 0.1 % of the signal.
pub fn mirror(sensor_count: usize) -> Scene {
    let (half, big_h, h, r, rho_m): (f64, f64, f64, f64, f64) = (1.0, 2.0, 1.0, 0.05, 0.9);
    let image = 2.0 * big_h - h;
    let sensors = sunflower(sensor_count, 0.3, 2.0)
        .into_iter()
        .map(|[x, y]| {
            let d = (x * x + y * y + h * h).sqrt();
            let direct = sphere_irradiance(r, d, h / d);
            let d_img = (x * x + y * y + image * image).sqrt();
            let caustic = rho_m * sphere_irradiance(r, d_img, image / d_img);
            Sensor {
                origin: [x, y, 0.5],
                dir: [0.0, 0.0, -1.0],
                total: direct + caustic,
                component: caustic,
            }
        })
        .collect();
    let mut rad = plastic("ground", 0.001);
    rad += "ground polygon floor\n0\n0\n12 -20 -20 0 20 -20 0 20 20 0 -20 20 0\n\n";
    rad += &format!("void mirror glass_mirror\n0\n0\n3 {rho_m} {rho_m} {rho_m}\n\n");
    rad += &format!(
        "glass_mirror polygon reflector\n0\n0\n12 {m} {m} {big_h} {m} {half} {big_h} {half} {half} {big_h} {half} {m} {big_h}\n\n",
        m = -half
    );
    rad += &lamp("lamp", [0.0, 0.0, h], r);
    // Flux onto the mirror, reflected, less what the lamp itself intercepts on the way down
    // (a sphere of radius r at distance 2(H - h) from the image, inside the mirror's cone).
    let omega_mirror = rectangle_solid_angle(half, half, big_h - h);
    let lamp_from_image = 2.0 * PI * (1.0 - (1.0 - (r / (2.0 * (big_h - h))).powi(2)).sqrt());
    Scene {
        name: "mirror".into(),
        title: "mirror caustic (image source)".into(),
        rad,
        sensors,
        map: MapOption::Caustic,
        wall_irradiance: None,
        map_flux: rho_m * sphere_flux(r) * (omega_mirror - lamp_from_image) / (4.0 * PI),
        gather_options: words("-ab 0 -dr 0"),
        classic: Vec::new(),
    }
}

/// Sensors of the focusing caustic at the receiver points `xy` (rays from 0.1 below the
/// receiver straight up, hitting its underside).
fn receiver_sensors(c: &Concentrator, xy: &[[f64; 2]], scale: Option<f64>) -> Vec<Sensor> {
    xy.iter()
        .map(|&[x, y]| {
            let e = c.caustic(x);
            Sensor {
                origin: [x, y, c.height - 0.1],
                dir: [0.0, 0.0, 1.0],
                total: e,
                component: scale.unwrap_or(e),
            }
        })
        .collect()
}

/// `n` points spread evenly over the rectangle `[x0, x1] x [-y1, y1]` (the R2 sequence),
/// deterministic.
fn rectangle_points(n: usize, x0: f64, x1: f64, y1: f64) -> Vec<[f64; 2]> {
    // The plastic number's reciprocals: the 2-D golden-ratio sequence.
    let g = 1.324_717_957_244_746;
    let (a1, a2) = (1.0 / g, 1.0 / (g * g));
    (0..n)
        .map(|i| {
            let (u, v) = ((0.5 + a1 * i as f64).fract(), (0.5 + a2 * i as f64).fract());
            [x0 + (x1 - x0) * u, y1 * (2.0 * v - 1.0)]
        })
        .collect()
}

/// Half length (y) of the receiver region the focus sensors use: the strips' ends are 0.3
/// away, their light spreads by `l alpha` (under 0.02) there and a quick run's kNN radius
/// is about 0.05 (docs/pmapbench.md, "focus").
const FOCUS_SENSOR_Y: f64 = 0.2;

/// The focusing caustic (a linear Fresnel concentrator, [`Concentrator::standard`]) on its
/// plateau: six tilted mirror strips throw the zenith sun onto the underside of a receiver
/// 1.5 above them, where their bands overlap in `|x| <= 0.129` at
/// `rho E_n sum cos(2 delta_j)` = 4.7 times the sun's normal irradiance. Sensors lie within
/// |x| <= 0.075 (a quick run's kNN radius, about 0.05, inside the plateau) and |y| <= 0.2;
/// the underside sees no direct sun, so the caustic map supplies the whole answer.
pub fn focus(sensor_count: usize) -> Scene {
    let c = Concentrator::standard();
    let x = c.plateau_half_width() - 0.054;
    let points = rectangle_points(sensor_count, -x, x, FOCUS_SENSOR_Y);
    focus_scene(
        &c,
        "focus",
        "focusing caustic (linear Fresnel concentrator), plateau",
        receiver_sensors(&c, &points, None),
    )
}

/// The focusing caustic's rims: sensors across both edges of the profile, from 0.04 inside
/// the plateau to 0.02 beyond the lit width, errors in units of the plateau (the rims fall
/// to zero). The kNN disc blurs the rims, so this scene measures that spatial bias against
/// the photon count, the bandwidth and bias compensation; its sensor errors are reported,
/// not bounded (tests/integration/focus_caustic.rs checks the rims).
pub fn focus_rim(sensor_count: usize) -> Scene {
    let c = Concentrator::standard();
    let (x0, x1) = (c.plateau_half_width() - 0.04, c.lit_half_width() + 0.02);
    let mut points = rectangle_points(sensor_count, x0, x1, FOCUS_SENSOR_Y);
    for p in points.iter_mut().skip(1).step_by(2) {
        p[0] = -p[0];
    }
    focus_scene(
        &c,
        "focusrim",
        "focusing caustic (linear Fresnel concentrator), rims",
        receiver_sensors(&c, &points, Some(c.plateau())),
    )
}

fn focus_scene(c: &Concentrator, name: &str, title: &str, sensors: Vec<Sensor>) -> Scene {
    Scene {
        name: name.into(),
        title: title.into(),
        rad: c.rad(),
        sensors,
        map: MapOption::Caustic,
        wall_irradiance: None,
        map_flux: c.reflected_flux(),
        gather_options: words("-ab 0 -dr 0"),
        classic: Vec::new(),
    }
}

/// Extinction, albedo and half size of the medium scene's cube (see [`medium`]).
const MEDIUM_ALBEDO: f64 = 0.8;
const MEDIUM_HALF: f64 = 8.0;
/// Radial shell width of the medium scene's reference fluence.
const MEDIUM_SHELL: f64 = 0.05;

/// A homogeneous medium (the global medium: extinction 1, albedo 0.5, isotropic) around a
/// light sphere, inside a black cube 8 mean free paths from it, measured through volume
/// photons (`-apv`). The global medium has no scattering sources (RADIANCE's rule), so a
/// ray's radiance is the photons' in-scattering alone: the line integral of
/// `albedo sigma_t phi_ms(r) / (4 pi) exp(-t)`, `phi_ms` the fluence of photons scattered at
/// least once (the map stores no first interactions). `phi_ms` comes from a random walk of
/// the scene's own ([`multiple_scatter_density`], 200000 walks: under 1 % noise where the
/// sensors look); the map's flux is the walk's stored flux. Sensor rays run along +x from
/// x = -4 to the wall, passing the light at 1 to 3 units.
pub fn medium(sensor_count: usize) -> Scene {
    let (r, a, half, dr) = (0.05, MEDIUM_ALBEDO, MEDIUM_HALF, MEDIUM_SHELL);
    let (density, stored) = multiple_scatter_density(200_000, r, sphere_flux(r), a, half, dr);
    let length = half + 4.0;
    let sensors = sunflower(sensor_count, 1.5, 3.0)
        .into_iter()
        .map(|[y, z]| {
            let n = 2000;
            let mut l = 0.0;
            for k in 0..n {
                let t = (k as f64 + 0.5) * length / n as f64;
                let x = -4.0 + t;
                let d = (x * x + y * y + z * z).sqrt();
                let rho = density[((d / dr) as usize).min(density.len() - 1)];
                l += (-t).exp() * a * rho / (4.0 * PI) * length / n as f64;
            }
            Sensor {
                origin: [-4.0, y, z],
                dir: [1.0, 0.0, 0.0],
                total: l,
                component: l,
            }
        })
        .collect();
    let mut rad = plastic("black", 0.0);
    for (k, f) in cube_faces(half).iter().enumerate() {
        rad += &format!("black polygon wall{k}\n0\n0\n12");
        for p in f {
            rad += &format!(" {} {} {}", p[0], p[1], p[2]);
        }
        rad += "\n\n";
    }
    rad += &lamp("lamp", [0.0; 3], r);
    Scene {
        name: "medium".into(),
        title: "homogeneous medium (volume photons, multiple scattering)".into(),
        rad,
        sensors,
        map: MapOption::Volume,
        map_flux: stored,
        wall_irradiance: None,
        // `-i-`: radiance along the ray, not irradiance; the medium goes to mkpmap too
        // (`sweep::medium_options`). `-ms .2`: 16 points along each ray.
        gather_options: words(&format!("-i- -ab 0 -ms .2 -me 1 1 1 -ma {a} {a} {a} -mg 0")),
        classic: Vec::new(),
    }
}

/// The six faces of the cube |x|, |y|, |z| <= `h`, counter-clockwise seen from inside
/// (normals inward: the lamp side is the front).
fn cube_faces(h: f64) -> [[[f64; 3]; 4]; 6] {
    let m = -h;
    [
        [[m, m, m], [h, m, m], [h, h, m], [m, h, m]],
        [[m, m, h], [m, h, h], [h, h, h], [h, m, h]],
        [[m, m, m], [m, m, h], [h, m, h], [h, m, m]],
        [[m, h, m], [h, h, m], [h, h, h], [m, h, h]],
        [[m, m, m], [m, h, m], [m, h, h], [m, m, h]],
        [[h, m, m], [h, m, h], [h, h, h], [h, h, m]],
    ]
}

/// splitmix64: the medium reference's own generator (it shares no code with mkpmap).
struct Walker(u64);

impl Walker {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn sphere(&mut self) -> [f64; 3] {
        let z = 2.0 * self.next() - 1.0;
        let p = 2.0 * PI * self.next();
        let s = (1.0 - z * z).max(0.0).sqrt();
        [s * p.cos(), s * p.sin(), z]
    }
}

/// `sigma_t` times the fluence of photons that have scattered at least once (the density of
/// their interactions), in radial shells of width `dr` around a Lambertian light sphere of
/// radius `radius` and flux `flux` at the origin, in an isotropic medium of extinction 1 and
/// albedo `albedo` filling the cube |x|, |y|, |z| < `half` (absorbed beyond, and by the
/// lamp when they fly back into it): the collision estimator over `walks` random walks. Also returns the total flux of those interactions
/// (what a volume map of the scene stores).
pub fn multiple_scatter_density(
    walks: usize,
    radius: f64,
    flux: f64,
    albedo: f64,
    half: f64,
    dr: f64,
) -> (Vec<f64>, f64) {
    let bins = ((3f64.sqrt() * half / dr).ceil() as usize).max(1);
    let mut hist = vec![0.0f64; bins];
    let mut rng = Walker(12345);
    let w = flux / walks as f64;
    for _ in 0..walks {
        let n = rng.sphere();
        let mut pos = n.map(|c| c * radius);
        // A uniform direction plus the normal, normalised, is cosine-distributed about it.
        let mut dir = loop {
            let u = rng.sphere();
            let d = [u[0] + n[0], u[1] + n[1], u[2] + n[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if l > 1e-9 {
                break d.map(|c| c / l);
            }
        };
        let mut scattered = false;
        loop {
            let s = -(1.0 - rng.next()).ln();
            if scattered && hits_sphere(pos, dir, s, radius) {
                // Back onto the lamp, which absorbs it (as mkpmap's light material does).
                break;
            }
            for k in 0..3 {
                pos[k] += dir[k] * s;
            }
            if pos.iter().any(|c| c.abs() >= half) {
                break;
            }
            if scattered {
                let r = (pos[0] * pos[0] + pos[1] * pos[1] + pos[2] * pos[2]).sqrt();
                hist[((r / dr) as usize).min(bins - 1)] += w;
            }
            if rng.next() >= albedo {
                break;
            }
            scattered = true;
            dir = rng.sphere();
        }
    }
    let stored = hist.iter().sum();
    let density = hist
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let (a, b) = (i as f64 * dr, (i + 1) as f64 * dr);
            h / (4.0 / 3.0 * PI * (b * b * b - a * a * a))
        })
        .collect();
    (density, stored)
}

/// Whether the flight from `p` along unit `d` over `len` meets the sphere of radius `r` at
/// the origin.
fn hits_sphere(p: [f64; 3], d: [f64; 3], len: f64, r: f64) -> bool {
    let b = p[0] * d[0] + p[1] * d[1] + p[2] * d[2];
    let c = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return false;
    }
    let t = -b - disc.sqrt();
    t > 0.0 && t < len
}

/// The whole suite, furnace reflectances first, with `sensor_count` sensors per scene.
pub fn all(sensor_count: usize) -> Vec<Scene> {
    let n = sensor_count.max(1);
    vec![
        furnace(0.3, n),
        furnace(0.5, n),
        furnace(0.8, n),
        plane(n),
        mirror(n),
        focus(n),
        focus_rim(n),
        medium(n),
    ]
}

pub(crate) fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(str::to_string).collect()
}

/// `rtrace -i` input for a scene's sensors.
pub fn sensor_input(sensors: &[Sensor]) -> String {
    sensors
        .iter()
        .map(|s| {
            format!(
                "{} {} {} {} {} {}\n",
                s.origin[0], s.origin[1], s.origin[2], s.dir[0], s.dir[1], s.dir[2]
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn furnace_series_sums_to_the_closed_form() {
        // rho' / (1 - rho') flux equals the sum of the bounce series.
        let s = furnace(0.5, 12);
        let rho_eff: f64 = 0.5 * (1.0 - 1e-4);
        let series: f64 = (1..200).map(|k| rho_eff.powi(k)).sum::<f64>() * sphere_flux(0.01);
        assert!((s.map_flux - series).abs() < 1e-12 * series);
        // The wall's indirect irradiance is E0 rho' / (1 - rho'); Classic -ab 2 gets two terms.
        let e0 = sphere_irradiance(0.01, 1.0, 1.0);
        let want = e0 * rho_eff / (1.0 - rho_eff);
        assert!((s.sensors[0].component - want).abs() < 1e-12 * want);
        let two = e0 * (rho_eff + rho_eff * rho_eff);
        assert!((s.classic[1].expected[0].1 - two).abs() < 1e-12 * two);
    }

    #[test]
    fn rectangle_solid_angle_limits() {
        // A huge square close by covers a hemisphere; a unit square at distance 1 is 2 pi / 3
        // (a cube face seen from the centre: 4 pi / 6).
        assert!((rectangle_solid_angle(1e6, 1e6, 1.0) - 2.0 * PI).abs() < 1e-5);
        assert!((rectangle_solid_angle(1.0, 1.0, 1.0) - 4.0 * PI / 6.0).abs() < 1e-12);
    }

    #[test]
    fn sensors_of_the_mirror_see_the_caustic_inside_the_footprint() {
        for s in mirror(50).sensors {
            // The line to the image (0, 0, 3) crosses z = 2 inside the mirror, and outside
            // the lamp's shadow (radius 0.05 at z = 1, i.e. 0.075 on the floor).
            let rho = s.origin[0].hypot(s.origin[1]);
            assert!(s.origin[0].abs() / 3.0 < 1.0 && s.origin[1].abs() / 3.0 < 1.0);
            assert!(rho > 0.075 * 2.0 && rho <= 2.0 + 1e-12);
            assert!(s.component > 0.0 && s.component < s.total);
        }
    }

    #[test]
    fn focus_sensors_stay_on_the_plateau_and_the_rims_span_it() {
        let c = Concentrator::standard();
        let plateau = c.plateau();
        let s = focus(200);
        assert_eq!(s.sensors.len(), 200);
        for x in &s.sensors {
            // On the plateau, 0.054 inside its edge, away from the strips' ends, below the
            // receiver looking up.
            assert!(x.origin[0].abs() <= c.plateau_half_width() - 0.05);
            assert!(x.origin[1].abs() <= FOCUS_SENSOR_Y);
            assert!((x.total / plateau - 1.0).abs() < 1e-12 && x.component == x.total);
            assert_eq!(x.dir, [0.0, 0.0, 1.0]);
            assert!(x.origin[2] < c.height && x.origin[2] > 1.0);
        }
        // The map holds what the strips reflect: rho E_n cos(delta) over each strip.
        assert!((s.map_flux - c.reflected_flux()).abs() < 1e-12);
        let rim = focus_rim(200);
        let (mut left, mut right, mut dark, mut full) = (0, 0, 0, 0);
        for x in &rim.sensors {
            assert_eq!(x.component, plateau);
            if x.origin[0] < 0.0 {
                left += 1;
            } else {
                right += 1;
            }
            dark += usize::from(x.total == 0.0);
            full += usize::from((x.total / plateau - 1.0).abs() < 1e-9);
        }
        // Both rims, and each profile runs from the plateau down to the dark.
        assert_eq!((left, right), (100, 100));
        assert!(dark > 10 && full > 10, "{dark} dark, {full} full");
    }

    #[test]
    fn fibonacci_points_are_unit_and_balanced() {
        let pts = fibonacci_sphere(12);
        let mut c = [0.0; 3];
        for p in &pts {
            assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-12);
            for k in 0..3 {
                c[k] += p[k] / 12.0;
            }
        }
        assert!(c.iter().all(|v| v.abs() < 0.1), "{c:?}");
    }
}
