//! Direct photon maps in rendering: `rpict`/`rtrace -ap file n` with a map `mkpmap -apd`
//! built. This is RADIANCE's debugging and validation mode for photon emission: when a
//! direct map is loaded, the direct calculation at every surface (and every `rtrace -I`
//! sensor) takes the irradiance of the direct photons there instead of sampling the light
//! sources, so an image or a sensor reading shows what the emission put where.
//!
//! RADIANCE (`direct()` in source.c, `multDirectPmap` in pmapsrc.c) evaluates the
//! material's direct coefficient for light arriving along the surface normal over a solid
//! angle of pi and multiplies it by the photon irradiance divided by pi (its density
//! estimate returns irradiance / pi). For a Lambertian surface of reflectance `rho` the
//! result is `rho E / pi`, the radiance the sampled direct light converges to. Shadow rays,
//! `-dt`, `-dc` and virtual sources (`-dr`) play no part. Everything else (specular rays,
//! the ambient calculation and any global or caustic map) is as without the direct map.
//!
//! The photons of a direct map are first hits only, so surfaces a source lights through
//! glass or by a mirror receive none: the mode is a check of emission, not a renderer.

use super::maps::PhotonMaps;
use crate::geom::Hit;
use crate::material::{Rgb, Shade};
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

impl PhotonMaps {
    /// A direct map is loaded (it replaces source sampling in the direct calculation).
    pub fn has_direct(&self) -> bool {
        self.direct.is_some()
    }

    /// The direct photon irradiance (W/m^2, RGB) at `pos` on a surface facing `normal`;
    /// zero without a direct map.
    pub fn direct_irradiance(&self, pos: [f64; 3], normal: [f64; 3]) -> [f64; 3] {
        self.direct
            .as_ref()
            .map_or([0.0; 3], |g| self.checked(g.irradiance(pos, normal)))
    }
}

/// The direct light at `hit` from the direct photon map, when the render has one: the
/// radiance `shade` reflects toward the ray (see the module docs). `None` without a direct
/// map (the direct calculation then samples the sources).
pub fn photon_direct(maps: Option<&Arc<PhotonMaps>>, hit: &Hit, shade: &Shade) -> Option<Rgb> {
    let maps = maps.filter(|m| m.has_direct())?;
    // The side the ray arrived on, as the photons record the side they arrived on.
    let normal = if hit.front { hit.normal } else { -hit.normal };
    let e = maps.direct_irradiance(hit.point.to_array(), normal.to_array());
    Some(reflected(shade, normal, e))
}

/// Radiance reflected by `shade` from irradiance `e` arriving on the side of `normal`:
/// the direct coefficient for light along the normal over pi steradians, times `e / pi`.
pub fn reflected(shade: &Shade, normal: DVec3, e: [f64; 3]) -> Rgb {
    shade.eval(normal, PI) * Rgb::from_slice(&e) / PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Material, Normal, ShadeParams, ShadingFrame};
    use crate::scene::{Args, Modifier, PrimType, Primitive};

    fn plastic(rho: f64, spec: f64) -> Material {
        let p = Primitive {
            modifier: Modifier::Void,
            kind: PrimType::Plastic,
            name: "m".into(),
            args: Args {
                strings: Vec::new(),
                ints: Vec::new(),
                reals: vec![rho, rho, rho, spec, 0.1],
            },
            pos: None,
        };
        Material::Normal(Normal::parse(&p).expect("plastic parses"))
    }

    #[test]
    fn lambertian_reflects_rho_e_over_pi() {
        // Exact: eval(n, pi) of a Lambertian is rho (cos 1 x pi / pi); no sampling involved,
        // so the tolerance is rounding only.
        let m = plastic(0.5, 0.0);
        let frame = ShadingFrame::new(-DVec3::Z, DVec3::Z);
        let shade = m.shade(&frame, &ShadeParams::default());
        let v = reflected(&shade, DVec3::Z, [10.0, 20.0, 30.0]);
        for (got, e) in [v.r, v.g, v.b].into_iter().zip([10.0, 20.0, 30.0]) {
            assert!(
                (got - 0.5 * e / PI).abs() < 1e-12,
                "{got} vs {}",
                0.5 * e / PI
            );
        }
    }

    #[test]
    fn no_light_reaches_a_surface_from_behind() {
        // Irradiance on the far side of an opaque surface reflects nothing toward the ray.
        let m = plastic(0.5, 0.0);
        let frame = ShadingFrame::new(-DVec3::Z, DVec3::Z);
        let shade = m.shade(&frame, &ShadeParams::default());
        let v = reflected(&shade, -DVec3::Z, [10.0; 3]);
        assert_eq!(v, Rgb::BLACK);
    }
}
