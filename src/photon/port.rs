//! Photon ports (`-apo mod`, `-apO file`): surfaces through which distant sources (sun,
//! sky `source`s) emit instead of from the scene cube's faces, so their photons start at
//! the windows of an interior instead of mostly missing it.
//!
//! As RADIANCE's `getPhotonPorts`:
//! * a port is every top-scene surface whose modifier, or the material its modifier chain
//!   reaches, is a port modifier; surfaces whose material is a light source are skipped;
//! * port shapes are those RADIANCE can partition: polygons, rings (discs), spheres and
//!   cylinders (other surfaces are an "illegal photon port" error);
//! * a port emits into the half space of its normal (`-apo`/`-apo+`), the opposite one
//!   (`-apo-`) or both (`-apo0`: two [`Port`]s). Curved ports use the normal at each point.
//!
//! Photons start just behind the port, on the source's side, so that the port's own
//! material acts on them first, "as if they had passed through it" (manual 2.2.4): a glass
//! window transmits or reflects them, an antimatter `void` port lets them pass unchanged.

use crate::geom::{Cone, Polygon, Ring, Sphere, Warnings};
use crate::material::Material;
use crate::scene::{Modifier, ObjIndex, PrimType};
use crate::source::{LightSource, SourceShape};
use crate::world::{TableId, World};
use glam::DVec3;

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
    #[error("illegal photon port \"{name}\": a {kind} (ports are polygons, rings, spheres or cylinders)")]
    IllegalShape { name: String, kind: String },
    #[error("photon port \"{0}\" is a degenerate surface")]
    Degenerate(String),
    #[error("photon ports were given, but the scene has no distant source (`source`) to emit through them")]
    NoDistantSource,
    #[error("no valid photon ports found: the port modifiers are used only by light sources")]
    NoValidPorts,
}

/// One emitting side of a port surface.
#[derive(Clone, Debug)]
pub struct Port {
    pub name: String,
    /// The port's primitive (top scene): its own surface never occludes it.
    pub prim: ObjIndex,
    pub shape: SourceShape,
    /// +1 when the port emits along the shape's (outward) normal, -1 against it.
    pub side: f64,
}

impl Port {
    /// Whether the emitting normal is the same everywhere (polygons and rings).
    pub fn is_flat(&self) -> bool {
        matches!(
            self.shape,
            SourceShape::Polygon { .. } | SourceShape::Ring { .. }
        )
    }

    /// The emitting normal of a flat port (photons enter the space it points into); the
    /// normal at the centre for curved ones.
    pub fn normal(&self) -> DVec3 {
        let n = match &self.shape {
            SourceShape::Polygon { polygon, .. } => polygon.normal,
            SourceShape::Ring { normal, .. } => *normal,
            shape => crate::source::partition::surface_point(shape, 0.5, 0.5).1,
        };
        n * self.side
    }
}

/// Whether `name` designates the port modifier of surface `prim`: its own modifier, or the
/// material its chain reaches (RADIANCE resolves ports through `findmaterial`).
fn is_port(world: &World, m: ObjIndex, name: &str) -> bool {
    if world.scene.get(m).name == name {
        return true;
    }
    world
        .material_in(TableId::Scene(0), m)
        .is_some_and(|e| world.scene.get(e.index).name == name)
}

/// The emitting shape of port surface `prim`.
fn port_shape(world: &World, index: ObjIndex) -> Result<SourceShape, PortError> {
    let prim = world.scene.get(index);
    let r = &prim.args.reals;
    let mut w = Warnings::default();
    let degenerate = |_| PortError::Degenerate(prim.name.clone());
    Ok(match prim.kind {
        PrimType::Polygon => {
            SourceShape::polygon(Polygon::from_args(r, &mut w).map_err(degenerate)?)
        }
        PrimType::Ring => {
            let g = Ring::from_args(r, &mut w).map_err(degenerate)?;
            SourceShape::Ring {
                centre: g.center,
                normal: g.normal,
                inner: g.inner,
                outer: g.outer,
            }
        }
        PrimType::Sphere => {
            let s = Sphere::from_args(r, false, &mut w).map_err(degenerate)?;
            SourceShape::Sphere {
                centre: s.center,
                radius: s.radius,
            }
        }
        PrimType::Cylinder => {
            let c = Cone::cylinder_from_args(r, false, &mut w).map_err(degenerate)?;
            SourceShape::Cylinder {
                base: c.p0,
                axis: c.axis,
                length: c.length,
                radius: c.r0,
                inward: false,
            }
        }
        kind => {
            return Err(PortError::IllegalShape {
                name: prim.name.clone(),
                kind: kind.to_string(),
            })
        }
    })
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
            if !is_port(world, m, &spec.modifier) {
                continue;
            }
            used = true;
            // A light source is no port (RADIANCE skips them too).
            let light = world
                .material_in(TableId::Scene(0), m)
                .is_some_and(|e| matches!(e.material, Material::Emitter(_)));
            if light {
                continue;
            }
            let index = index as ObjIndex;
            let shape = port_shape(world, index)?;
            let sides: &[f64] = match spec.side {
                PortSide::Front => &[1.0],
                PortSide::Back => &[-1.0],
                PortSide::Both => &[1.0, -1.0],
            };
            for &side in sides {
                ports.push(Port {
                    name: prim.name.clone(),
                    prim: index,
                    shape: shape.clone(),
                    side,
                });
            }
        }
        if !used {
            return Err(PortError::Unused(spec.modifier.clone()));
        }
    }
    if ports.is_empty() && !specs.is_empty() {
        return Err(PortError::NoValidPorts);
    }
    if !ports.is_empty() && !world.sources.iter().any(LightSource::is_distant) {
        // Skies are distant glows, not in `world.sources`: look at every photon emitter.
        if !crate::source::photon_emitters(world)
            .iter()
            .any(LightSource::is_distant)
        {
            return Err(PortError::NoDistantSource);
        }
    }
    Ok(ports)
}
