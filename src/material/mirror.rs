//! `mirror`: a perfect specular reflector (RADIANCE `m_mirror`). Its back is black. An
//! optional alternate material shades every ray that is not a virtual-source ray of this
//! mirror (`void`: the mirror is invisible to them); virtual sources are the source code's
//! business and are not produced here.

use super::args::{index_in, last_modifier, ArgCheck};
use super::color::Rgb;
use super::frame::ShadingFrame;
use super::scatter::{Medium, PhotonOutcome, PhotonPath, PhotonScatter, SpawnKind, SpecularRay};
use super::{Alternate, MaterialError};
use crate::scene::{Modifier, Primitive, Scene};
use rand::Rng;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    pub color: Rgb,
    /// The alternate material for non-source rays, if a string argument names one.
    pub alternate: Option<Alternate>,
}

impl Mirror {
    pub fn parse(prim: &Primitive, scene: &Scene) -> Result<Mirror, MaterialError> {
        let check = ArgCheck::new(
            prim,
            "0 or 1 strings (alternate material), 0 ints, 3 reals: red green blue",
        );
        let s = check.strings(0, 1)?;
        check.no_ints()?;
        let r = check.reals(&[3])?;
        let alternate = match s.first() {
            None => None,
            Some(name) => Some(resolve_alternate(prim, scene, name)?),
        };
        Ok(Mirror {
            color: Rgb::from_slice(r),
            alternate,
        })
    }

    /// The reflected ray; `None` on the back (black).
    pub fn reflection(&self, frame: &ShadingFrame) -> Option<SpecularRay> {
        if !frame.front() {
            return None;
        }
        let o = frame.oriented(false);
        Some(SpecularRay {
            dir: o.mirror_dir(),
            weight: self.color * frame.pattern,
            adjust: 1.0,
            kind: SpawnKind::Reflected,
            medium: Medium::Inherit,
        })
    }

    /// The photon map's mirror: roulette by the mean reflectance, never stored (its
    /// alternate material is ignored, as RADIANCE's photon map does).
    pub fn scatter_photon<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        rng: &mut R,
    ) -> PhotonScatter {
        let Some(ray) = self.reflection(frame) else {
            return PhotonScatter::absorbed();
        };
        if rng.gen::<f64>() >= ray.weight.avg() {
            return PhotonScatter::absorbed();
        }
        PhotonScatter {
            store: false,
            outcome: PhotonOutcome::Scattered {
                dir: ray.dir,
                flux: ray.weight.normalized_to_avg(),
                path: PhotonPath::SpecularReflection,
                medium: Medium::Inherit,
            },
        }
    }
}

/// An alternate-material string argument (illum, mirror): `void` or a modifier defined
/// earlier.
pub fn resolve_alternate(
    prim: &Primitive,
    scene: &Scene,
    name: &str,
) -> Result<Alternate, MaterialError> {
    match last_modifier(scene, index_in(scene, prim), name) {
        Some(Modifier::Void) => Ok(Alternate::Void),
        Some(Modifier::Index(i)) => Ok(Alternate::Material(i)),
        None => Err(MaterialError::UndefinedModifier {
            prim: super::error::PrimLabel::of(prim),
            name: name.to_string(),
        }),
    }
}
