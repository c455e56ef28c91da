//! Virtual sources in the direct calculation (`-dr`, `-dp`): building the images at start-up
//! with RADIANCE's visibility pretest, sampling them, and the shadow rays that follow a
//! path off each relay mirror in turn (the geometry is [`crate::source::virtual`]).
//!
//! A shadow ray toward an image must reach its first relay's front without being blocked,
//! then continues reflected toward the next relay or the real source; transmitting
//! surfaces on the way colour it as they do ordinary shadow rays. The `-dp` pretest
//! (RADIANCE's `vstestvis`) samples points on the relay and tests whether the parent source
//! is visible from them: an image none of whose points see the parent is dropped, and one
//! whose points all see it is lit without testing the legs beyond its first relay.
//! (The pretest samples are drawn from a stream of their own, so results stay
//! deterministic.)

use super::trace::Tracer;
use crate::geom::{Hit, IndexChain, MaterialRef, Ray};
use crate::material::{ClipAction, ClipSet, Material, Rgb};
use crate::sampling::SampleRng;
use crate::scene::PrimType;
use crate::source::r#virtual::{project_sources, relay_mirrors, Leg, RelayMirror, VirtualSource};
use crate::source::{LightSource, SourceSample};
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

/// Sampling domain of the pretest streams.
const PRETEST_DOMAIN: u64 = 0x7265_6c61;
/// RADIANCE's least number of pretest samples, and how many tries each may take.
const MIN_PRETEST: usize = 16;
const PRETEST_TRIES: usize = 32;
/// Most images kept, whatever `-dr` (a hall of mirrors grows geometrically).
const MAX_IMAGES: usize = 4096;
/// Most surfaces one leg of a shadow ray passes through.
const MAX_LEG_PASSES: usize = 64;

/// The relays and images a tracer samples.
#[derive(Clone, Debug, Default)]
pub(crate) struct Relays {
    pub mirrors: Vec<RelayMirror>,
    pub images: Vec<VirtualSource>,
    pub warnings: Vec<String>,
}

impl Tracer {
    /// The mirrors and images of this tracer's world for `-dr` and `-dp` (empty with -dr 0).
    pub(crate) fn build_relays(&self) -> Relays {
        let d = &self.params().direct;
        if d.relays <= 0 {
            return Relays::default();
        }
        let world = self.world();
        let (mirrors, warnings) = relay_mirrors(world);
        let candidates = project_sources(&world.sources, &mirrors, d.relays, MAX_IMAGES);
        let mut relays = Relays {
            mirrors,
            images: Vec::with_capacity(candidates.len()),
            warnings,
        };
        // Candidates come parents first; a dropped parent drops its children, and kept
        // images are renumbered.
        let mut renumber: Vec<Option<usize>> = Vec::with_capacity(candidates.len());
        for (k, mut image) in candidates.into_iter().enumerate() {
            let parent = match image.parent {
                None => None,
                Some(p) => match renumber.get(p).copied().flatten() {
                    Some(q) => Some(q),
                    None => {
                        renumber.push(None);
                        continue;
                    }
                },
            };
            image.parent = parent;
            match self.pretest(&relays, &image, k as u64) {
                Pretest::Hidden => renumber.push(None),
                verdict => {
                    image.unobstructed = verdict == Pretest::Clear;
                    relays.images.push(image);
                    renumber.push(Some(relays.images.len() - 1));
                }
            }
        }
        relays
    }

    /// RADIANCE's pretest of an image: can points on its first relay see its parent?
    fn pretest(&self, relays: &Relays, image: &VirtualSource, index: u64) -> Pretest {
        let density = self.params().direct.pretest_density;
        if density <= 0 {
            return Pretest::Partial;
        }
        let Some(m) = image.path.first().and_then(|&i| relays.mirrors.get(i)) else {
            return Pretest::Partial;
        };
        let parent = match image.parent {
            None => Target::Real(&self.world().sources[image.root]),
            Some(p) => Target::Image(&relays.images[p]),
        };
        let r2 = m.radius * m.radius;
        let n = match &parent.source().shape {
            crate::source::SourceShape::Distant { .. } => {
                let cube = self.scene_cube();
                if cube > 0.0 {
                    32.0 * r2 / (cube * cube) * density as f64 + 0.5
                } else {
                    MIN_PRETEST as f64
                }
            }
            shape => {
                let d2 = (shape.centre() - m.centre).length_squared();
                if d2 <= 1e-12 {
                    2.0 * PI * density as f64 + 0.5
                } else {
                    2.0 * PI * (1.0 - (1.0 / (1.0 + r2 / d2)).sqrt()) * density as f64 + 0.5
                }
            }
        };
        let n = (n as usize).max(MIN_PRETEST);
        let mut rng = crate::sampling::stream(self.seed(), PRETEST_DOMAIN, index);
        let (e1, e2) = crate::sampling::basis(m.normal);
        let mut samples = Vec::new();
        let mut legs = Vec::new();
        let (mut tries, mut ok, mut lit) = (0usize, 0usize, 0usize);
        for _ in 0..n {
            // A point on the relay: uniform over its disc, kept if on the surface.
            let point = loop {
                if tries >= n * PRETEST_TRIES {
                    return Pretest::Partial; // too small a target to judge
                }
                tries += 1;
                let (a, b): (f64, f64) = (rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
                let p = m.centre + (e1 * a + e2 * b) * m.radius;
                let probe = Ray {
                    origin: p + m.normal * m.radius,
                    dir: -m.normal,
                    t_min: 0.0,
                };
                if let Some(t) = m.intersect(&probe, 2.0 * m.radius) {
                    break probe.at(t);
                }
            };
            let at = surface_point(point, m.normal, m.radius);
            samples.clear();
            let src = parent.source();
            let d = &self.params().direct;
            src.samples(point, d.sampling, 1.0, &mut rng, &mut samples);
            if let Target::Image(v) = parent {
                samples.retain(|s| v.unfold(&relays.mirrors, point, s.dir, s.dist, &mut legs));
            }
            if samples.is_empty() {
                continue;
            }
            let s = samples[rng.gen_range(0..samples.len())];
            ok += 1;
            let t = match parent {
                Target::Real(src) => self.leg_to_source(&at, &s, src),
                Target::Image(v) => self.image_shadow(relays, &at, &s, v),
            };
            if t.bright() > 1e-6 {
                lit += 1;
            }
            if lit > 0 && lit < ok {
                return Pretest::Partial;
            }
        }
        if lit == 0 {
            Pretest::Hidden
        } else {
            Pretest::Clear
        }
    }

    /// Appends the samples of image `k` at `point` that have a real path off its relays.
    pub(crate) fn relay_samples(
        &self,
        k: usize,
        point: DVec3,
        rng: &mut SampleRng,
        out: &mut Vec<SourceSample>,
    ) {
        let relays = self.relays();
        let Some(v) = relays.images.get(k) else {
            return;
        };
        let d = &self.params().direct;
        let start = out.len();
        v.source.samples(point, d.sampling, d.jitter, rng, out);
        let mut legs = Vec::new();
        let mut i = start;
        while i < out.len() {
            if v.unfold(&relays.mirrors, point, out[i].dir, out[i].dist, &mut legs) {
                i += 1;
            } else {
                out.swap_remove(i);
            }
        }
    }

    /// Transmission of a shadow ray from `hit` toward a sample of image `k`, relays'
    /// reflectance not included (black if blocked).
    pub(crate) fn relay_shadow(&self, hit: &Hit, sample: &SourceSample, k: usize) -> Rgb {
        let relays = self.relays();
        match relays.images.get(k) {
            Some(v) => self.image_shadow(relays, hit, sample, v),
            None => Rgb::BLACK,
        }
    }

    fn image_shadow(
        &self,
        relays: &Relays,
        hit: &Hit,
        sample: &SourceSample,
        v: &VirtualSource,
    ) -> Rgb {
        let mut legs: Vec<Leg> = Vec::with_capacity(v.path.len() + 1);
        if !v.unfold(
            &relays.mirrors,
            hit.point,
            sample.dir,
            sample.dist,
            &mut legs,
        ) {
            return Rgb::BLACK;
        }
        let root = &self.world().sources[v.root];
        // Past a prism the path's direction comes from functions: no pretest shortcut, and
        // the last leg must find the source.
        let redirected = v.redirected(&relays.mirrors);
        let mut trans = Rgb::WHITE;
        let mut from = *hit;
        for (k, leg) in legs.iter().enumerate() {
            match leg.mirror.and_then(|i| relays.mirrors.get(i)) {
                Some(m) => {
                    let ray = from.spawn_ray(leg.dir);
                    // Stop short of the relay: it is known to be there (unfold found it),
                    // measured from the spawned origin (a sensor's offset can be larger
                    // than the margin).
                    let to_relay = m
                        .intersect(&ray, 2.0 * leg.length + 1.0)
                        .unwrap_or(leg.length);
                    let reach = to_relay
                        - crate::geom::ray::offset_distance(
                            ray.origin + leg.dir * leg.length,
                            m.radius,
                        ) * 4.0;
                    match self.leg_transmission(ray, reach.max(0.0), None, root) {
                        Some(t) => trans *= t * leg.coef,
                        None => return Rgb::BLACK,
                    }
                    if k == 0 && v.unobstructed && !redirected {
                        return trans;
                    }
                    from = surface_point(leg.origin + leg.dir * leg.length, m.normal, m.radius);
                }
                None if redirected => {
                    trans *= self.redirected_leg(&from, leg.dir, root);
                }
                None => {
                    let s = SourceSample {
                        dir: leg.dir,
                        dist: leg.length,
                        omega: sample.omega,
                    };
                    trans *= self.leg_to_source(&from, &s, root);
                }
            }
        }
        trans
    }

    /// A shadow ray from `from` to a real source sample.
    fn leg_to_source(&self, from: &Hit, s: &SourceSample, src: &LightSource) -> Rgb {
        let ray = from.spawn_ray(s.dir);
        let reach = if s.dist.is_finite() {
            s.dist * (1.0 + 1e-6) + 1e-9
        } else {
            f64::INFINITY
        };
        self.leg_transmission(ray, reach, Some(src), src)
            .unwrap_or(Rgb::BLACK)
    }

    /// The last leg of a path through a prism: its direction must reach the source (a
    /// distant one within its cone; a local one by hitting it).
    fn redirected_leg(&self, from: &Hit, dir: DVec3, src: &LightSource) -> Rgb {
        if let crate::source::SourceShape::Distant {
            direction,
            half_angle,
            ..
        } = &src.shape
        {
            if dir.dot(*direction) < half_angle.cos() {
                return Rgb::BLACK;
            }
            let s = SourceSample {
                dir,
                dist: f64::INFINITY,
                omega: 0.0,
            };
            return self.leg_to_source(from, &s, src);
        }
        // Local: find the source along the ray, then test the way there.
        let world = self.world();
        let mut ray = from.spawn_ray(dir);
        let mut travelled = 0.0;
        for _ in 0..MAX_LEG_PASSES {
            super::counter::count_ray();
            let Some(h) = world.geometry.intersect(&ray, f64::INFINITY) else {
                return Rgb::BLACK;
            };
            travelled += h.t;
            if src.is_hit_by(&h) {
                let s = SourceSample {
                    dir,
                    dist: travelled,
                    omega: 0.0,
                };
                return self.leg_to_source(from, &s, src);
            }
            ray = h.spawn_ray(dir);
        }
        Rgb::BLACK
    }

    /// What passes along `ray` up to `reach` (or until `target` is hit): `None` if blocked.
    /// `illum_target` is the real source the light comes from (an illum's own rules).
    fn leg_transmission(
        &self,
        mut ray: Ray,
        mut reach: f64,
        target: Option<&LightSource>,
        illum_target: &LightSource,
    ) -> Option<Rgb> {
        let world = self.world();
        let mut trans = Rgb::WHITE;
        let mut clip = ClipSet::default();
        for _ in 0..MAX_LEG_PASSES {
            super::counter::count_ray();
            let Some(h) = world.geometry.intersect(&ray, reach) else {
                return Some(trans);
            };
            if target.is_some_and(|t| t.is_hit_by(&h)) {
                return Some(trans);
            }
            let frame = crate::world::shading_frame(&h, ray.dir);
            let entry = world.material(h.material);
            let clipped = !clip.0.is_empty()
                && matches!(h.material, MaterialRef::Scene { scene: 0, index } if clip.contains(index));
            let (weight, dir) = match entry.map(|e| e.material) {
                _ if clipped => (Rgb::WHITE, ray.dir),
                Some(Material::Antimatter(a)) => {
                    if let ClipAction::Continue(set) = a.hit(&frame, &clip, false) {
                        clip = set;
                    }
                    (Rgb::WHITE, ray.dir)
                }
                _ => self.shadow_at(entry, &h, &frame, illum_target)?,
            };
            trans *= weight;
            if trans.max() < 1e-6 {
                return None;
            }
            ray = h.spawn_ray(dir);
            reach -= h.t;
            if reach <= 0.0 {
                return Some(trans);
            }
        }
        None
    }

    /// Side of the scene's bounding cube (RADIANCE's octree cube, for distant pretests).
    fn scene_cube(&self) -> f64 {
        let b = self.world().geometry.bounds();
        let s = (b.max - b.min).max_element();
        if s.is_finite() {
            s
        } else {
            0.0
        }
    }
}

/// What the pretest found.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pretest {
    Hidden,
    Partial,
    Clear,
}

/// The source the pretest looks for from a relay.
#[derive(Clone, Copy)]
enum Target<'a> {
    Real(&'a LightSource),
    Image(&'a VirtualSource),
}

impl Target<'_> {
    fn source(&self) -> &LightSource {
        match self {
            Target::Real(s) => s,
            Target::Image(v) => &v.source,
        }
    }
}

/// A point on a relay, as a hit rays can be spawned from.
fn surface_point(point: DVec3, normal: DVec3, extent: f64) -> Hit {
    Hit {
        t: 0.0,
        point,
        normal,
        shading_normal: normal,
        front: true,
        uv: [0.0; 2],
        object_to_world: None,
        chain: IndexChain::single(u32::MAX),
        scene: u32::MAX,
        mesh: None,
        kind: PrimType::Polygon,
        material: MaterialRef::Void,
        extent,
    }
}

#[cfg(test)]
mod tests {
    //! Virtual sources against closed forms: a small sphere of radiance `L` and radius `r`
    //! seen on its axis from distance `d` gives `E = pi L r^2 / d^2` within `r^2/(4 d^2)`
    //! relative (the exact cone `2 pi (1 - sqrt(1 - r^2/d^2))`), and its image in a mirror
    //! of reflectance `rho` gives `rho` times that from the image's position.
    use super::super::params::RenderParams;
    use super::super::trace::Tracer;
    use super::super::tracer::{RayTracer, TraceRequest};
    use crate::scene::{load_str, LoadOptions};
    use crate::world::World;
    use glam::DVec3;
    use std::f64::consts::PI;
    use std::sync::Arc;

    const R: f64 = 0.02;
    const L: f64 = 100.0;
    const RHO: f64 = 0.8;

    /// A bulb at z = 1 over a mirror floor (`half` its half width) at z = 0.
    fn scene(half: f64, extra: &str) -> Arc<World> {
        let text = format!(
            "void light lamp 0 0 3 {L} {L} {L}\nlamp sphere bulb 0 0 4 0 0 1 {R}\n\
             void mirror silver 0 0 3 {RHO} {RHO} {RHO}\n\
             silver polygon floor 0 0 12 -{half} -{half} 0 {half} -{half} 0 {half} {half} 0 -{half} {half} 0\n{extra}"
        );
        let scene = load_str(&text, "test", &LoadOptions::default()).expect("scene parses");
        Arc::new(World::from_scene(scene).expect("world builds"))
    }

    fn tracer(w: Arc<World>, relays: i32) -> Tracer {
        let mut p = RenderParams::rtrace_defaults();
        p.direct.threshold = 0.0;
        p.direct.relays = relays;
        Tracer::new(w, p)
    }

    /// Irradiance at `p` on a sensor facing down.
    fn down(t: &Tracer, p: DVec3) -> f64 {
        let req = TraceRequest {
            irradiance_at_hit: false,
            sample_index: 0,
        };
        t.irradiance(p, -DVec3::Z, &req).r
    }

    fn sphere_e(d2: f64, cos: f64) -> f64 {
        L * PI * R * R * cos / d2
    }

    fn close(got: f64, want: f64, rel: f64, what: &str) {
        assert!(
            (got - want).abs() <= rel * want,
            "{what}: got {got}, want {want} (rel tol {rel})"
        );
    }

    #[test]
    fn mirror_image_adds_inverse_square_light() {
        let w = scene(50.0, "");
        let with = tracer(w.clone(), 1);
        let without = tracer(w, 0);
        assert_eq!(with.virtual_source_count(), 1);
        assert_eq!(without.virtual_source_count(), 0);
        // (Not on the axis: there the bulb itself shadows its image.)
        for x in [0.3, 0.5, 1.5] {
            let p = DVec3::new(x, 0.0, 2.0);
            let direct = sphere_e(1.0 + x * x, 1.0 / (1.0 + x * x).sqrt());
            let image = RHO * sphere_e(9.0 + x * x, 3.0 / (9.0 + x * x).sqrt());
            // Tolerance: the cone-vs-pi r^2/d^2 difference (r^2/(4 d^2) = 1e-4) and the
            // off-axis cosine taken at the centre (varies by about r/d across the sphere).
            close(down(&without, p), direct, 2e-3, "-dr 0");
            close(down(&with, p), direct + image, 2e-3, "-dr 1");
        }
    }

    #[test]
    fn image_needs_a_path_off_the_mirror() {
        // A 1 x 1 mirror: from (3, 0, 2) the reflection point would be at x = 0.75, off it.
        let w = scene(0.5, "");
        let t = tracer(w, 1);
        let p = DVec3::new(3.0, 0.0, 2.0);
        close(
            down(&t, p),
            sphere_e(10.0, 1.0 / 10f64.sqrt()),
            2e-3,
            "off the mirror",
        );
        let q = DVec3::new(0.5, 0.0, 2.0);
        let both =
            sphere_e(1.25, 1.0 / 1.25f64.sqrt()) + RHO * sphere_e(9.25, 3.0 / 9.25f64.sqrt());
        close(down(&t, q), both, 2e-3, "on the mirror");
    }

    #[test]
    fn blocked_second_leg_and_pretest() {
        // An opaque disc at z = 0.5 (radius 0.2) hides the bulb from the mirror's middle,
        // not from a point above the bulb: at (0.1, 0, 2), whose reflection point is at
        // x = 0.025, only the direct light remains.
        let disc =
            "void plastic black 0 0 5 0 0 0 0 0\nblack ring shade 0 0 8 0 0 0.5 0 0 1 0 0.2\n";
        let t = tracer(scene(50.0, disc), 1);
        assert_eq!(t.virtual_source_count(), 1, "partly visible: kept");
        let p = DVec3::new(0.1, 0.0, 2.0);
        close(
            down(&t, p),
            sphere_e(1.01, 1.0 / 1.01f64.sqrt()),
            2e-3,
            "blocked image",
        );
        // Farther out the path passes the disc: direct plus image.
        let q = DVec3::new(1.5, 0.0, 2.0);
        let both =
            sphere_e(3.25, 1.0 / 3.25f64.sqrt()) + RHO * sphere_e(11.25, 3.0 / 11.25f64.sqrt());
        close(down(&t, q), both, 2e-3, "passing the disc");
        // A wide shade hides the bulb from the whole mirror: the pretest drops the image.
        let wide =
            "void plastic black 0 0 5 0 0 0 0 0\nblack ring shade 0 0 8 0 0 0.5 0 0 1 0 60\n";
        let t = tracer(scene(50.0, wide), 1);
        assert_eq!(t.virtual_source_count(), 0, "hidden: dropped by -dp");
    }

    #[test]
    fn two_mirrors_two_relays() {
        // Parallel mirrors at z = 0 (up) and z = 3 (down), bulb at z = 1: with -dr 2 the
        // image of the image (bulb -> ceiling mirror -> floor) lies at z = -5; at the point
        // (x, 0, 2) looking down, the images below are at z = -1 (rho) and z = -5 (rho^2).
        let ceiling = "silver polygon top 0 0 12 -50 -50 3 -50 50 3 50 50 3 50 -50 3\n";
        let w = scene(50.0, ceiling);
        let t1 = tracer(w.clone(), 1);
        let t2 = tracer(w, 2);
        assert_eq!(t1.virtual_source_count(), 2);
        assert_eq!(t2.virtual_source_count(), 4);
        let x: f64 = 0.5;
        let p = DVec3::new(x, 0.0, 2.0);
        let e = |h: f64| sphere_e(h * h + x * x, h / (h * h + x * x).sqrt());
        let one = e(1.0) + RHO * e(3.0);
        let two = one + RHO * RHO * e(7.0);
        close(down(&t1, p), one, 2e-3, "-dr 1");
        close(down(&t2, p), two, 2e-3, "-dr 2");
    }

    /// The sun overhead through a horizontal prism1 pane at z = 2 that sends light along
    /// (0.5, 0, -1) with coefficient 0.6 (and rays going up straight up): the floor under
    /// x in [0, 2] sees the virtual sun along (-0.5, 0, 1), so E = 0.6 E_sun cos, with
    /// cos = 1/sqrt(1.25); the pane's own shadow (x in [-1, 1]) gets no real sun. RADIANCE
    /// 6.0a's rtrace -I gives 0.03209816 and 0.09190956 at x = 0.5 and 1.5.
    #[test]
    fn sun_through_a_prism() {
        let text = crate::source::r#virtual::SUN_THROUGH_PRISM1;
        let scene = load_str(text, "test", &LoadOptions::default()).expect("parses");
        let w = Arc::new(World::from_scene(scene).expect("builds"));
        let t = tracer(w, 1);
        assert_eq!(t.virtual_source_count(), 1);
        let req = TraceRequest {
            irradiance_at_hit: false,
            sample_index: 0,
        };
        let e = |x: f64| t.irradiance(DVec3::new(x, 0.0, 1e-3), DVec3::Z, &req).r;
        let sun = 1000.0 * 2.0 * PI * (1.0 - 0.25f64.to_radians().cos());
        let virt = 0.6 * sun / 1.25f64.sqrt();
        // Sampling the sun's disc and the image's: within 1e-4 relative of the closed form.
        close(e(0.5), virt, 1e-4, "virtual only");
        close(e(1.5), virt + sun, 1e-4, "virtual and real");
        close(e(3.0), sun, 1e-4, "real only");
        assert_eq!(e(-0.5), 0.0, "in the pane's shadow, outside its beam");
    }
}
