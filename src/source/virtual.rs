//! Virtual light sources (RADIANCE's "relays", `-dr`): the images of light sources in planar
//! mirrors and light-redirecting `prism1`/`prism2` surfaces, which the direct calculation
//! samples like ordinary sources.
//!
//! As in RADIANCE (`virtuals.c`, `m_mirror.c`): every top-scene polygon or ring whose
//! material is `mirror` is a relay surface. Each source in front of a relay gets an image
//! reflected through the relay's plane; with `-dr N` images of images are made up to `N`
//! reflections deep (a relay never images its own image). A point is lit by an image only
//! along a path that really reflects off each relay in turn, from the front:
//! [`VirtualSource::unfold`] follows such a path backwards from the lit point and fails
//! where it would miss a relay, which also confines the image to the beam the relay can
//! send (RADIANCE's spot around the relay). The light arriving is the source's radiance
//! times the product of the relays' reflectances.
//!
//! Prisms (RADIANCE's `m_direct.c`, `dir_proj`): every direction of a top-scene polygon or
//! ring made of `prism1` (one) or `prism2` (two) is a relay of its own. A source's image is
//! its projection through the surface's plane by the shear the functions give at the
//! surface's centre for light arriving from the source ([`crate::material::Prism::projection`],
//! mirrored too when the light is sent back to the source's side). A path toward such an
//! image must meet the surface (from either side); there the functions, evaluated for the
//! path's ray with `DxA DyA DzA` toward the source relayed, give the onward direction and
//! the coefficient (the [`Leg::coef`]). Beyond a prism the distance to the source is not
//! known, so the last leg must find the source itself ([`VirtualSource::redirected`]). A
//! relay never images the images of the same surface.
//!
//! What this module does not do is trace shadows: the renderer tests each path (and runs
//! RADIANCE's `-dp` visibility pretest) with its own shadow rays.
//!
//! Not handled: mirrors and prisms used as an `illum`'s alternate (RADIANCE supports that),
//! patterns on mirrors (the bare reflectance is used), and relays inside instances or
//! meshes (RADIANCE ignores those too).

use super::{LightSource, SourceShape};
use crate::func::ray::RayVars;
use crate::geom::polygon::Vertices;
use crate::geom::{Polygon, Ray, Ring, Warnings};
use crate::material::{EmitterKind, Material, Prism, Rgb};
use crate::scene::{Modifier, ObjIndex, PrimType};
use crate::world::{TableId, World};
use glam::{DAffine3, DVec3};

/// A planar mirror that relays light.
#[derive(Clone, Debug)]
pub struct RelayMirror {
    /// The surface primitive in the top scene.
    pub prim: ObjIndex,
    pub name: String,
    /// Unit normal: the reflecting (front) side.
    pub normal: DVec3,
    /// Plane offset: `normal . p` on the plane.
    pub offset: f64,
    /// Reflectance (the mirror's colour).
    pub color: Rgb,
    /// Centre and radius of the smallest disc about the centre holding the surface.
    pub centre: DVec3,
    pub radius: f64,
    /// A prism1/prism2 direction (`None`: a mirror).
    pub redirect: Option<RelayPrism>,
    shape: MirrorShape,
}

/// One direction of a light-redirecting surface.
#[derive(Clone, Copy, Debug)]
pub struct RelayPrism {
    pub prism: Prism,
    /// Which of its directions (0, or 1 for prism2's second).
    pub projection: usize,
}

#[derive(Clone, Debug)]
enum MirrorShape {
    Polygon(Polygon),
    Ring(Ring),
}

impl RelayMirror {
    /// Distance along `ray` at which it meets the mirror surface, if before `t_max`.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<f64> {
        match &self.shape {
            MirrorShape::Polygon(p) => p.intersect(ray, t_max),
            MirrorShape::Ring(r) => r.intersect(ray, t_max),
        }
    }

    /// Signed distance of `p` in front of the plane.
    pub fn height(&self, p: DVec3) -> f64 {
        self.normal.dot(p) - self.offset
    }

    /// The mirror image of a point.
    pub fn reflect_point(&self, p: DVec3) -> DVec3 {
        p - self.normal * (2.0 * self.height(p))
    }

    /// The mirror image of a direction.
    pub fn reflect_dir(&self, d: DVec3) -> DVec3 {
        d - self.normal * (2.0 * self.normal.dot(d))
    }
}

/// The relay surfaces of a world: top-scene polygons and rings made of `mirror` (with or
/// without an alternate material), and one relay per direction of those made of `prism1`
/// or `prism2`. Other surfaces made of these are named in the warnings, as RADIANCE's
/// "secondary sources not supported".
pub fn relay_mirrors(world: &World) -> (Vec<RelayMirror>, Vec<String>) {
    let mut mirrors = Vec::new();
    let mut warnings = Vec::new();
    for (i, prim) in world.scene.prims.iter().enumerate() {
        if !prim.kind.is_surface() {
            continue;
        }
        let Modifier::Index(m) = prim.modifier else {
            continue;
        };
        let Some(entry) = world.material_in(TableId::Scene(0), m) else {
            continue;
        };
        let (color, redirects) = match entry.material {
            Material::Mirror(mirror) => (mirror.color, Vec::new()),
            Material::Prism(prism) => (
                Rgb::WHITE,
                (0..prism.direction_count())
                    .map(|projection| RelayPrism {
                        prism: *prism,
                        projection,
                    })
                    .collect(),
            ),
            _ => continue,
        };
        let mut w = Warnings::default();
        let r = &prim.args.reals;
        let shape = match prim.kind {
            PrimType::Polygon => Polygon::from_args(r, &mut w).ok().map(MirrorShape::Polygon),
            PrimType::Ring => Ring::from_args(r, &mut w).ok().map(MirrorShape::Ring),
            _ => {
                warnings.push(format!(
                    "{} \"{}\": secondary sources not supported (only polygon and ring mirrors and prisms relay light)",
                    prim.kind, prim.name
                ));
                None
            }
        };
        let Some(shape) = shape else { continue };
        let (normal, offset, centre, radius) = match &shape {
            MirrorShape::Polygon(p) => {
                let n = p.vertices.len().max(1) as f64;
                let centre = p.vertices.iter().copied().sum::<DVec3>() / n;
                let radius = p
                    .vertices
                    .iter()
                    .map(|v| (*v - centre).length())
                    .fold(0.0, f64::max);
                (p.normal, p.offset, centre, radius)
            }
            MirrorShape::Ring(g) => (g.normal, g.normal.dot(g.center), g.center, g.outer),
        };
        if radius <= 0.0 {
            continue;
        }
        let relay = RelayMirror {
            prim: i as ObjIndex,
            name: prim.name.clone(),
            normal,
            offset,
            color,
            centre,
            radius,
            redirect: None,
            shape,
        };
        if redirects.is_empty() {
            mirrors.push(relay);
        } else {
            for r in redirects {
                mirrors.push(RelayMirror {
                    redirect: Some(r),
                    ..relay.clone()
                });
            }
        }
    }
    (mirrors, warnings)
}

/// The image of a light source in one or more mirrors.
#[derive(Clone, Debug)]
pub struct VirtualSource {
    /// The reflected source: its shape, spot aim and name are the image's; `prim` is still
    /// the real source's surface (which the last leg of a shadow ray must reach).
    pub source: LightSource,
    /// Index of the real source in `World::sources`.
    pub root: usize,
    /// The image this one reflects (`None`: the real source itself), as an index into the
    /// virtual source list.
    pub parent: Option<usize>,
    /// The relays a path to this image reflects off, as indices into the mirror list,
    /// nearest the lit point first.
    pub path: Vec<usize>,
    /// Where the source each relay of `path` relays lies (same order): the image beyond
    /// it, or the real source (prisms' `DxA DyA DzA`).
    pub aims: Vec<Aim>,
    /// Product of the relays' reflectances (prisms' coefficients come per path, with the
    /// legs).
    pub coefficient: Rgb,
    /// The `-dp` pretest found the relay's view of the parent unobstructed: only the leg
    /// to the first relay needs a shadow ray.
    pub unobstructed: bool,
}

/// Where a relayed source lies, seen from a relay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Aim {
    /// A local source's centre.
    Point(DVec3),
    /// A distant source's direction.
    Direction(DVec3),
}

impl Aim {
    fn of(src: &LightSource) -> Aim {
        match &src.shape {
            SourceShape::Distant { direction, .. } => Aim::Direction(*direction),
            shape => Aim::Point(shape.centre()),
        }
    }

    /// Unit direction from `p` toward it (zero when at it).
    pub fn from(&self, p: DVec3) -> DVec3 {
        match self {
            Aim::Direction(d) => *d,
            Aim::Point(c) => (*c - p).normalize_or_zero(),
        }
    }
}

/// One straight piece of a path toward an image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    pub origin: DVec3,
    pub dir: DVec3,
    /// Distance to the relay this leg ends on, or to the real source's sample point
    /// (infinite past a prism: the last leg must find the source).
    pub length: f64,
    /// The relay the leg ends on (`None`: the last leg, to the real source).
    pub mirror: Option<usize>,
    /// The prism coefficient where the leg ends (1 for mirrors and the last leg).
    pub coef: f64,
}

impl VirtualSource {
    /// The light-source radiance this image sends before the relays' reflectance.
    pub fn radiance(&self) -> Rgb {
        self.source.radiance()
    }

    /// Some relay of the path is a prism: the path's direction after it comes from
    /// functions, so the last leg must be checked to reach the source.
    pub fn redirected(&self, mirrors: &[RelayMirror]) -> bool {
        self.path
            .iter()
            .any(|&i| mirrors.get(i).is_some_and(|m| m.redirect.is_some()))
    }

    /// The real path from `origin` toward a sample of this image in unit direction `dir` at
    /// distance `dist`: one leg per relay, each hitting its relay's front, then the leg to
    /// the real source. `None` when the path misses a relay or comes at it from behind.
    pub fn unfold(
        &self,
        mirrors: &[RelayMirror],
        origin: DVec3,
        dir: DVec3,
        dist: f64,
        legs: &mut Vec<Leg>,
    ) -> bool {
        legs.clear();
        let (mut o, mut d, mut rest) = (origin, dir, dist);
        for (k, &mi) in self.path.iter().enumerate() {
            let Some(m) = mirrors.get(mi) else {
                return false;
            };
            if m.redirect.is_none() && d.dot(m.normal) >= 0.0 {
                return false;
            }
            let ray = Ray {
                origin: o,
                dir: d,
                t_min: 0.0,
            };
            let Some(t) = m.intersect(&ray, rest) else {
                return false;
            };
            let at = o + d * t;
            let (next, coef) = match &m.redirect {
                None => (m.reflect_dir(d).normalize(), 1.0),
                Some(r) => {
                    let toward = self.aims.get(k).map_or(DVec3::ZERO, |a| a.from(at));
                    let vars = RayVars {
                        dir: d,
                        normal: m.normal,
                        point: at,
                        dist: t,
                        shadow_dist: t,
                        rdot: -d.dot(m.normal),
                        uv: [0.0; 2],
                    };
                    match r.prism.redirect(r.projection, &vars, toward) {
                        Some(x) => (x.dir, x.coef),
                        None => return false,
                    }
                }
            };
            legs.push(Leg {
                origin: o,
                dir: d,
                length: t,
                mirror: Some(mi),
                coef,
            });
            o = at;
            d = next;
            rest = if m.redirect.is_some() {
                f64::INFINITY
            } else {
                rest - t
            };
        }
        legs.push(Leg {
            origin: o,
            dir: d,
            length: rest,
            mirror: None,
            coef: 1.0,
        });
        true
    }
}

/// The images of `sources` in `mirrors`, up to `relays` reflections deep, without the
/// visibility pretest (parents come before their children). `max_images` bounds the list
/// (a hall of mirrors grows it geometrically).
pub fn project_sources(
    sources: &[LightSource],
    mirrors: &[RelayMirror],
    relays: i32,
    max_images: usize,
) -> Vec<VirtualSource> {
    let mut out: Vec<VirtualSource> = Vec::new();
    if relays <= 0 || mirrors.is_empty() {
        return out;
    }
    for (root, s) in sources.iter().enumerate() {
        let mut frontier: Vec<Option<usize>> = vec![None];
        for _ in 0..relays {
            let mut next = Vec::new();
            for parent in frontier {
                let (src, last) = match parent {
                    None => (s.clone(), None),
                    Some(p) => (out[p].source.clone(), out[p].path.first().copied()),
                };
                for (mi, m) in mirrors.iter().enumerate() {
                    // A surface never relays its own images (a prism2's two directions are
                    // one surface).
                    if last.is_some_and(|l| mirrors[l].prim == m.prim) || out.len() >= max_images {
                        continue;
                    }
                    if let Some(prev) = last {
                        if !beyond_relay(&mirrors[prev], m) {
                            continue;
                        }
                    }
                    let Some(image) = reflect_source(&src, m) else {
                        continue;
                    };
                    let (path, aims, coefficient) = match parent {
                        None => (vec![mi], vec![Aim::of(&src)], m.color),
                        Some(p) => {
                            let mut path = vec![mi];
                            path.extend_from_slice(&out[p].path);
                            let mut aims = vec![Aim::of(&src)];
                            aims.extend_from_slice(&out[p].aims);
                            (path, aims, out[p].coefficient * m.color)
                        }
                    };
                    out.push(VirtualSource {
                        source: image,
                        root,
                        parent,
                        path,
                        aims,
                        coefficient,
                        unobstructed: false,
                    });
                    next.push(Some(out.len() - 1));
                }
            }
            frontier = next;
        }
    }
    out
}

/// Mirror `m` can relay the light leaving relay `prev`: some of it lies in front of `prev`
/// (RADIANCE's `getdisk` side test).
fn beyond_relay(prev: &RelayMirror, m: &RelayMirror) -> bool {
    let d = prev.height(m.centre);
    if d > 0.0 {
        return true;
    }
    // Behind: only if the disc reaches through the plane.
    let cos = prev.normal.dot(m.normal);
    d * d < m.radius * m.radius * (1.0 - cos * cos)
}

/// The image of `src` in `m`, if some of `src` is in front of the mirror (RADIANCE's
/// `mir_proj` extreme-point test) and, for glows, within their radius of it; for a prism
/// relay, its projection ([`project_source`]).
pub fn reflect_source(src: &LightSource, m: &RelayMirror) -> Option<LightSource> {
    if let Some(r) = &m.redirect {
        return project_source(src, m, r);
    }
    let front = match &src.shape {
        SourceShape::Distant {
            direction,
            half_angle,
            ..
        } => direction.dot(m.normal) > -half_angle.sin(),
        shape => {
            let (centre, reach) = shape_disc(shape);
            m.height(centre) + reach > 1e-9 * (1.0 + centre.abs().max_element())
        }
    };
    if !front {
        return None;
    }
    if let EmitterKind::Glow { max_radius } = src.emitter.kind {
        let d = (src.shape.centre() - m.centre).length() - m.radius;
        if max_radius <= 0.0 || d > max_radius {
            return None;
        }
    }
    let shape = image_shape(&src.shape, m)?;
    let mut emitter = src.emitter;
    if let EmitterKind::Spot(spot) = &mut emitter.kind {
        spot.aim = m.reflect_dir(spot.aim).normalize();
    }
    Some(LightSource {
        prim: src.prim,
        name: format!("{} in {}", src.name, m.name),
        material: src.material,
        emitter,
        shape,
        spot_mean_cosine: src.spot_mean_cosine,
    })
}

/// A centre and radius holding the shape.
fn shape_disc(shape: &SourceShape) -> (DVec3, f64) {
    match shape {
        SourceShape::Polygon {
            polygon, centroid, ..
        } => {
            let r = polygon
                .vertices
                .iter()
                .map(|v| (*v - *centroid).length())
                .fold(0.0, f64::max);
            (*centroid, r)
        }
        SourceShape::Sphere { centre, radius } => (*centre, *radius),
        SourceShape::Ring { centre, outer, .. } => (*centre, *outer),
        SourceShape::Cylinder { length, radius, .. } => (
            shape.centre(),
            (0.25 * length * length + radius * radius).sqrt(),
        ),
        SourceShape::Distant { .. } => (shape.centre(), 0.0),
    }
}

/// How a relay maps a source onto its image: a mirror's reflection or a prism's affine
/// projection. One [`image_shape`] serves both, so the two kinds of virtual source are
/// built the same way.
trait SourceImage {
    fn point(&self, p: DVec3) -> DVec3;
    /// The image of a unit direction, `None` when it degenerates.
    fn direction(&self, v: DVec3) -> Option<DVec3>;
    /// The image's length of a segment `length` long along unit `axis`.
    fn length_along(&self, axis: DVec3, length: f64) -> f64;
    /// True when the map mirrors space (a polygon's winding must be reversed again).
    fn mirrors(&self) -> bool;
}

impl SourceImage for RelayMirror {
    fn point(&self, p: DVec3) -> DVec3 {
        self.reflect_point(p)
    }
    fn direction(&self, v: DVec3) -> Option<DVec3> {
        Some(self.reflect_dir(v).normalize())
    }
    fn length_along(&self, _axis: DVec3, length: f64) -> f64 {
        length
    }
    fn mirrors(&self) -> bool {
        true
    }
}

/// Points through the projection, directions through its linear part.
impl SourceImage for DAffine3 {
    fn point(&self, p: DVec3) -> DVec3 {
        self.transform_point3(p)
    }
    fn direction(&self, v: DVec3) -> Option<DVec3> {
        let w = self.transform_vector3(v).normalize_or_zero();
        (w != DVec3::ZERO).then_some(w)
    }
    fn length_along(&self, axis: DVec3, length: f64) -> f64 {
        self.transform_vector3(axis * length).length()
    }
    fn mirrors(&self) -> bool {
        self.matrix3.determinant() < 0.0
    }
}

/// A source shape's image (sizes kept as RADIANCE keeps a source's radius).
fn image_shape(shape: &SourceShape, map: &impl SourceImage) -> Option<SourceShape> {
    Some(match shape {
        SourceShape::Polygon { polygon, .. } => {
            let mut points: Vec<DVec3> = polygon.vertices.iter().map(|p| map.point(*p)).collect();
            // A mirroring map reverses the winding: reversing it again keeps the image's
            // front facing where the relayed light goes.
            if map.mirrors() {
                points.reverse();
            }
            let mut w = Warnings::default();
            SourceShape::polygon(Polygon::new(Vertices::new(points), &mut w).ok()?)
        }
        SourceShape::Sphere { centre, radius } => SourceShape::Sphere {
            centre: map.point(*centre),
            radius: *radius,
        },
        SourceShape::Ring {
            centre,
            normal,
            inner,
            outer,
        } => SourceShape::Ring {
            centre: map.point(*centre),
            normal: map.direction(*normal)?,
            inner: *inner,
            outer: *outer,
        },
        SourceShape::Cylinder {
            base,
            axis,
            length,
            radius,
            inward,
        } => SourceShape::Cylinder {
            base: map.point(*base),
            axis: map.direction(*axis)?,
            length: map.length_along(*axis, *length),
            radius: *radius,
            inward: *inward,
        },
        SourceShape::Distant {
            direction,
            half_angle,
            solid_angle,
        } => SourceShape::Distant {
            direction: map.direction(*direction)?,
            half_angle: *half_angle,
            solid_angle: *solid_angle,
        },
    })
}

/// The image of `src` through one direction of a prism (RADIANCE's `dir_proj` and
/// `makevsrc`): light from the source toward the relay's centre must meet the surface, and
/// the functions there must redirect it (not straight through, not along the plane).
pub fn project_source(src: &LightSource, m: &RelayMirror, r: &RelayPrism) -> Option<LightSource> {
    let (origin, incoming) = match &src.shape {
        SourceShape::Distant { direction, .. } => {
            (m.centre + *direction * (2.0 * m.radius + 1.0), -*direction)
        }
        shape => {
            let from = shape.centre();
            let d = (m.centre - from).normalize_or_zero();
            if d == DVec3::ZERO {
                return None;
            }
            (from, d)
        }
    };
    let test = Ray {
        origin,
        dir: incoming,
        t_min: 0.0,
    };
    m.intersect(&test, f64::INFINITY)?;
    let pm = r
        .prism
        .projection(r.projection, m.centre, incoming, m.normal, m.offset)?;
    if pm.abs_diff_eq(DAffine3::IDENTITY, 1e-12) {
        return None;
    }
    if let EmitterKind::Glow { max_radius } = src.emitter.kind {
        let d = (src.shape.centre() - m.centre).length() - m.radius;
        if max_radius <= 0.0 || d > max_radius {
            return None;
        }
    }
    let shape = image_shape(&src.shape, &pm)?;
    let mut emitter = src.emitter;
    if let EmitterKind::Spot(spot) = &mut emitter.kind {
        spot.aim = pm.transform_vector3(spot.aim).normalize_or_zero();
        if spot.aim == DVec3::ZERO {
            return None;
        }
    }
    Some(LightSource {
        prim: src.prim,
        name: format!("{} through {}", src.name, m.name),
        material: src.material,
        emitter,
        shape,
        spot_mean_cosine: src.spot_mean_cosine,
    })
}

/// A test scene: the sun overhead through a horizontal prism1 pane at z = 2 that sends
/// light along (0.5, 0, -1) with coefficient 0.6, over a grey floor.
#[cfg(test)]
pub(crate) const SUN_THROUGH_PRISM1: &str =
    "void light sunmat 0 0 3 1000 1000 1000\nsunmat source sun 0 0 4 0 0 1 0.5\n\
    void plastic floormat 0 0 5 .5 .5 .5 0 0\n\
    floormat polygon floor 0 0 12 -5 -5 0 5 -5 0 5 5 0 -5 5 0\n\
    void prism1 redir 5 .6 if(Dz,0,.5) 0 if(Dz,1,-1) .\n0\n0\n\
    redir polygon window 0 0 12 -1 -1 2 1 -1 2 1 1 2 -1 1 2\n";

#[cfg(test)]
mod prism_tests {
    use super::*;
    use crate::scene::{load_str, LoadOptions};

    #[test]
    fn sun_through_a_constant_prism() {
        let text = SUN_THROUGH_PRISM1;
        let scene = load_str(text, "test", &LoadOptions::default()).expect("parses");
        let world = World::from_scene(scene).expect("builds");
        let (mirrors, warnings) = relay_mirrors(&world);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(mirrors.len(), 1);
        let images = project_sources(&world.sources, &mirrors, 2, 100);
        assert_eq!(images.len(), 1, "{images:?}");
    }
}
