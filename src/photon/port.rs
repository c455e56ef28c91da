//! Photon ports (`-apo mod`, `-apO file`): surfaces through which distant sources (sun,
//! sky `source`s) emit instead of from a disc around the whole scene, so their photons start
//! at the windows of an interior instead of mostly missing it.
//!
//! A port emits into the half space of its normal (`-apo`/`-apo+`), the opposite one
//! (`-apo-`) or both (`-apo0`). The flux a port passes from a source is the source's
//! radiance times the port's area times the cone's projected solid angle on that side;
//! occlusion outside the port is not checked (a port is taken to see its sources).
//! Polygons only for now. An antimatter port (e.g. modifier `void`) is invisible to photons
//! as any antimatter surface is.

use crate::geom::{Polygon, Warnings};
use crate::material::Rgb;
use crate::scene::{Modifier, ObjIndex, PrimType};
use crate::source::shape::{cone_direction, mean_cosine_in_cone};
use crate::source::{LightSource, SourceShape};
use crate::world::World;
use glam::DVec3;

/// Cone quadrature per dimension for a port's projected solid angle.
const QUADRATURE: usize = 24;

/// Which side a port emits to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortSide {
    /// Along the surface normal (`-apo`, `-apo+`).
    Front,
    /// Against it (`-apo-`).
    Back,
    /// Both (`-apo0`).
    Both,
}

/// A port modifier as given on the command line.
#[derive(Clone, Debug, PartialEq)]
pub struct PortSpec {
    pub modifier: String,
    pub side: PortSide,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PortError {
    #[error("photon port modifier \"{0}\" is used by no surface of the scene")]
    Unused(String),
    #[error("photon port \"{name}\" is a {kind}: only polygons can be ports (not yet supported)")]
    NotPolygon { name: String, kind: String },
    #[error("photon port \"{0}\" is a degenerate polygon")]
    Degenerate(String),
    #[error("photon ports were given, but the scene has no distant source (`source`) to emit through them")]
    NoDistantSource,
}

/// One emitting side of a port polygon.
#[derive(Clone, Debug)]
pub struct Port {
    pub name: String,
    /// The port's primitive (top scene): its own surface never occludes it.
    pub prim: ObjIndex,
    pub shape: SourceShape,
    /// Unit normal of the emitting side.
    pub normal: DVec3,
}

/// The port sides of the scene's surfaces with the given modifiers.
pub fn collect(world: &World, specs: &[PortSpec]) -> Result<Vec<Port>, PortError> {
    let scene = &world.scene;
    let mut ports = Vec::new();
    for spec in specs {
        let mut used = false;
        for (index, prim) in scene.prims.iter().enumerate() {
            if !prim.kind.is_surface() {
                continue;
            }
            let Modifier::Index(m) = prim.modifier else {
                continue;
            };
            if scene.get(m).name != spec.modifier {
                continue;
            }
            used = true;
            if prim.kind != PrimType::Polygon {
                return Err(PortError::NotPolygon {
                    name: prim.name.clone(),
                    kind: prim.kind.to_string(),
                });
            }
            let polygon = Polygon::from_args(&prim.args.reals, &mut Warnings::default())
                .map_err(|_| PortError::Degenerate(prim.name.clone()))?;
            let n = polygon.normal;
            let shape = SourceShape::polygon(polygon);
            let sides: &[f64] = match spec.side {
                PortSide::Front => &[1.0],
                PortSide::Back => &[-1.0],
                PortSide::Both => &[1.0, -1.0],
            };
            for &s in sides {
                ports.push(Port {
                    name: prim.name.clone(),
                    prim: index as ObjIndex,
                    shape: shape.clone(),
                    normal: n * s,
                });
            }
        }
        if !used {
            return Err(PortError::Unused(spec.modifier.clone()));
        }
    }
    if !ports.is_empty() && !world.sources.iter().any(LightSource::is_distant) {
        return Err(PortError::NoDistantSource);
    }
    Ok(ports)
}

impl Port {
    /// Flux that `source` (distant) sends through this side, and the mean cosine over its
    /// cone (the weight normaliser of [`Port::sample`]).
    pub fn flux(&self, source: &LightSource) -> (Rgb, f64) {
        let SourceShape::Distant {
            direction,
            half_angle,
            solid_angle,
        } = source.shape
        else {
            return (Rgb::BLACK, 0.0);
        };
        let cos_max = half_angle.cos();
        // Directions of travel are -to_source: count the port's side facing the source.
        let mean = mean_cosine_in_cone(direction, cos_max, -self.normal, QUADRATURE);
        (
            source.emitter.radiance * (self.shape.area() * solid_angle * mean),
            mean,
        )
    }

    /// An emission point and direction of travel from four uniform numbers, and the weight
    /// that keeps the mean flux of samples at [`Port::flux`].
    pub fn sample(&self, source: &LightSource, mean_cos: f64, u: [f64; 4]) -> (DVec3, DVec3, f64) {
        let SourceShape::Distant {
            direction,
            half_angle,
            ..
        } = source.shape
        else {
            return (DVec3::ZERO, DVec3::Z, 0.0);
        };
        let point = self.point(u[0], u[1]);
        let dir = -cone_direction(direction, half_angle.cos(), u[2], u[3]);
        let w = if mean_cos > 0.0 {
            dir.dot(self.normal).max(0.0) / mean_cos
        } else {
            0.0
        };
        (point, dir, w)
    }

    /// A point uniform on the polygon (rejection in its bounding rectangle).
    fn point(&self, s: f64, t: f64) -> DVec3 {
        let SourceShape::Polygon {
            polygon,
            centroid,
            u,
            v,
            umin,
            umax,
            vmin,
            vmax,
            ..
        } = &self.shape
        else {
            return DVec3::ZERO;
        };
        let (mut a, mut b) = (s, t);
        for k in 0..64u64 {
            let p = *centroid + *u * (umin + a * (umax - umin)) + *v * (vmin + b * (vmax - vmin));
            if polygon.contains(p) {
                return p;
            }
            let h = crate::sampling::mix64(a.to_bits() ^ b.to_bits().rotate_left(17) ^ k);
            a = (h >> 11) as f64 / (1u64 << 53) as f64;
            b = (crate::sampling::mix64(h) >> 11) as f64 / (1u64 << 53) as f64;
        }
        *centroid
    }
}
