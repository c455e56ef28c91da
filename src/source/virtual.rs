//! Virtual light sources (RADIANCE's "relays", `-dr`): the images of light sources in planar
//! mirrors, which the direct calculation samples like ordinary sources.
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
//! What this module does not do is trace shadows: the renderer tests each path (and runs
//! RADIANCE's `-dp` visibility pretest) with its own shadow rays.
//!
//! Not handled: `prism1`/`prism2` relays and mirrors used as an `illum`'s alternate (RADIANCE
//! supports both), patterns on mirrors (the bare reflectance is used), and relays inside
//! instances or meshes (RADIANCE ignores those too).

use super::{LightSource, SourceShape};
use crate::geom::polygon::Vertices;
use crate::geom::{Polygon, Ray, Ring, Warnings};
use crate::material::{EmitterKind, Material, Rgb};
use crate::scene::{Modifier, ObjIndex, PrimType};
use crate::world::{TableId, World};
use glam::DVec3;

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
    shape: MirrorShape,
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
/// without an alternate material). Other surfaces made of mirror are named in the warnings,
/// as RADIANCE's "secondary sources not supported".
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
        let Material::Mirror(mirror) = entry.material else {
            continue;
        };
        let mut w = Warnings::default();
        let r = &prim.args.reals;
        let shape = match prim.kind {
            PrimType::Polygon => Polygon::from_args(r, &mut w).ok().map(MirrorShape::Polygon),
            PrimType::Ring => Ring::from_args(r, &mut w).ok().map(MirrorShape::Ring),
            _ => {
                warnings.push(format!(
                    "{} \"{}\": secondary sources not supported (only polygon and ring mirrors relay light)",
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
        mirrors.push(RelayMirror {
            prim: i as ObjIndex,
            name: prim.name.clone(),
            normal,
            offset,
            color: mirror.color,
            centre,
            radius,
            shape,
        });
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
    /// Product of the relays' reflectances.
    pub coefficient: Rgb,
    /// The `-dp` pretest found the relay's view of the parent unobstructed: only the leg
    /// to the first relay needs a shadow ray.
    pub unobstructed: bool,
}

/// One straight piece of a path toward an image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    pub origin: DVec3,
    pub dir: DVec3,
    /// Distance to the relay this leg ends on, or to the real source's sample point.
    pub length: f64,
    /// The relay the leg ends on (`None`: the last leg, to the real source).
    pub mirror: Option<usize>,
}

impl VirtualSource {
    /// The light-source radiance this image sends before the relays' reflectance.
    pub fn radiance(&self) -> Rgb {
        self.source.radiance()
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
        for &mi in &self.path {
            let Some(m) = mirrors.get(mi) else {
                return false;
            };
            if d.dot(m.normal) >= 0.0 {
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
            legs.push(Leg {
                origin: o,
                dir: d,
                length: t,
                mirror: Some(mi),
            });
            o += d * t;
            d = m.reflect_dir(d).normalize();
            rest -= t;
        }
        legs.push(Leg {
            origin: o,
            dir: d,
            length: rest,
            mirror: None,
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
                    if Some(mi) == last || out.len() >= max_images {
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
                    let (path, coefficient) = match parent {
                        None => (vec![mi], m.color),
                        Some(p) => {
                            let mut path = vec![mi];
                            path.extend_from_slice(&out[p].path);
                            (path, out[p].coefficient * m.color)
                        }
                    };
                    out.push(VirtualSource {
                        source: image,
                        root,
                        parent,
                        path,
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
/// `mir_proj` extreme-point test) and, for glows, within their radius of it.
pub fn reflect_source(src: &LightSource, m: &RelayMirror) -> Option<LightSource> {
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
    let shape = reflect_shape(&src.shape, m)?;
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

fn reflect_shape(shape: &SourceShape, m: &RelayMirror) -> Option<SourceShape> {
    Some(match shape {
        SourceShape::Polygon { polygon, .. } => {
            // Reflection reverses the winding; reversing the order again keeps the image's
            // front facing where the reflected light goes.
            let points: Vec<DVec3> = polygon
                .vertices
                .iter()
                .rev()
                .map(|p| m.reflect_point(*p))
                .collect();
            let mut w = Warnings::default();
            SourceShape::polygon(Polygon::new(Vertices::new(points), &mut w).ok()?)
        }
        SourceShape::Sphere { centre, radius } => SourceShape::Sphere {
            centre: m.reflect_point(*centre),
            radius: *radius,
        },
        SourceShape::Ring {
            centre,
            normal,
            inner,
            outer,
        } => SourceShape::Ring {
            centre: m.reflect_point(*centre),
            normal: m.reflect_dir(*normal).normalize(),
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
            base: m.reflect_point(*base),
            axis: m.reflect_dir(*axis).normalize(),
            length: *length,
            radius: *radius,
            inward: *inward,
        },
        SourceShape::Distant {
            direction,
            half_angle,
            solid_angle,
        } => SourceShape::Distant {
            direction: m.reflect_dir(*direction).normalize(),
            half_angle: *half_angle,
            solid_angle: *solid_angle,
        },
    })
}
