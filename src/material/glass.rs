//! `glass`: RADIANCE's thin pane (its `m_glass`), one reflected and one transmitted ray with
//! the pane's internal reflections summed in closed form, so a single surface stands for both
//! faces. The argument is the transmissivity at normal incidence (light not absorbed in one
//! pass); the default index is 1.52. ray.html gives the conversion from the usually measured
//! transmittance, [`transmissivity_from_transmittance`].

use super::args::ArgCheck;
use super::color::Rgb;
use super::frame::{ShadingFrame, FTINY};
use super::scatter::{
    roulette, Medium, PhotonOutcome, PhotonPath, PhotonScatter, SpawnKind, SpecularRay,
};
use super::MaterialError;
use crate::scene::Primitive;
use rand::Rng;

/// RADIANCE's default refractive index of glass.
pub const GLASS_INDEX: f64 = 1.52;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Glass {
    pub transmissivity: Rgb,
    pub index: f64,
}

/// A hit on glass: the pane's reflectance and transmittance for this incidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlassShade {
    pub reflected: SpecularRay,
    pub transmitted: SpecularRay,
}

/// ray.html's formula for the transmissivity `tn` of a pane of 1.52 glass with measured
/// normal transmittance `tt`.
pub fn transmissivity_from_transmittance(tt: f64) -> f64 {
    ((0.840_252_843_5 + 0.007_252_223_9 * tt * tt).sqrt() - 0.916_653_066_1) / 0.003_626_111_9 / tt
}

impl Glass {
    pub fn parse(prim: &Primitive) -> Result<Glass, MaterialError> {
        let check = ArgCheck::new(
            prim,
            "0 strings, 0 ints, 3 or 4 reals: red green blue [index]",
        );
        check.strings(0, 0)?;
        check.no_ints()?;
        let r = check.reals(&[3, 4])?;
        let index = r.get(3).copied().unwrap_or(GLASS_INDEX);
        if index <= 0.0 {
            return Err(check.error(format!("refractive index {index} is not positive")));
        }
        Ok(Glass {
            transmissivity: Rgb::from_slice(r),
            index,
        })
    }

    /// Reflectance and transmittance of the pane for incidence cosine `pdot`, per channel of
    /// the normal transmissivity `tn`: Fresnel for each polarisation, summed over the
    /// inter-reflections inside the pane, with the path length growing as `1 / cos2`.
    pub fn pane(&self, tn: Rgb, pdot: f64) -> (Rgb, Rgb) {
        let n = self.index;
        let cos2 = ((1.0 - 1.0 / (n * n)) + pdot * pdot / (n * n)).sqrt();
        // Grey panes (the usual case) take the power once: it is most of a hit's cost.
        let tau = if tn.r == tn.g && tn.g == tn.b {
            Rgb::gray(tn.r.max(0.0).powf(1.0 / cos2))
        } else {
            tn.map(|t| t.max(0.0).powf(1.0 / cos2))
        };
        let r1e = ((pdot - n * cos2) / (pdot + n * cos2)).powi(2);
        let r1m = ((1.0 / pdot - n / cos2) / (1.0 / pdot + n / cos2)).powi(2);
        let trans = tau.map(|d| {
            let d2 = d * d;
            0.5 * d
                * ((1.0 - r1e).powi(2) / (1.0 - r1e * r1e * d2)
                    + (1.0 - r1m).powi(2) / (1.0 - r1m * r1m * d2))
        });
        let refl = tau.map(|d| {
            let d2 = d * d;
            0.5 * (r1e * (1.0 + (1.0 - 2.0 * r1e) * d2) / (1.0 - r1e * r1e * d2)
                + r1m * (1.0 + (1.0 - 2.0 * r1m) * d2) / (1.0 - r1m * r1m * d2))
        });
        (refl, trans)
    }

    /// Prepares a hit (both sides alike).
    pub fn shade(&self, frame: &ShadingFrame) -> GlassShade {
        let o = frame.oriented(true);
        let pdot = o.pdot.max(FTINY);
        let (refl, trans) = self.pane(self.transmissivity * frame.pattern, pdot);
        let through = if o.has_texture {
            let p = o.dir + o.pert * (2.0 * (1.0 - self.index));
            let len = p.length();
            if len > 0.0 {
                p / len
            } else {
                o.dir
            }
        } else {
            o.dir
        };
        GlassShade {
            reflected: SpecularRay {
                dir: (o.dir + o.pnorm * (2.0 * o.pdot)).normalize(),
                weight: refl,
                adjust: 1.0,
                kind: SpawnKind::Reflected,
                medium: Medium::Inherit,
            },
            transmitted: SpecularRay {
                dir: through,
                weight: trans,
                adjust: 1.0,
                kind: SpawnKind::Transmitted,
                medium: Medium::Inherit,
            },
        }
    }

    /// The photon map's glass: roulette between transmission and reflection by their mean
    /// values; never stored. The flux factor is the chosen component's colour normalised
    /// (RADIANCE uses the transmissivity colour for both, the same for neutral glass).
    pub fn scatter_photon<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        rng: &mut R,
    ) -> PhotonScatter {
        let s = self.shade(frame);
        let weights = [s.transmitted.weight.avg(), s.reflected.weight.avg()];
        let outcome = match roulette(rng.gen(), &weights) {
            None => PhotonOutcome::Absorbed,
            Some(0) => PhotonOutcome::Scattered {
                dir: s.transmitted.dir,
                flux: s.transmitted.weight.normalized_to_avg(),
                path: PhotonPath::SpecularTransmission,
                medium: Medium::Inherit,
            },
            Some(_) => PhotonOutcome::Scattered {
                dir: s.reflected.dir,
                flux: s.reflected.weight.normalized_to_avg(),
                path: PhotonPath::SpecularReflection,
                medium: Medium::Inherit,
            },
        };
        PhotonScatter {
            store: false,
            outcome,
        }
    }
}

impl GlassShade {
    /// The rays RADIANCE spawns (those with any brightness).
    pub fn rays(&self) -> super::SpecularRays {
        let mut rays = super::SpecularRays::new();
        for r in [self.transmitted, self.reflected] {
            if r.weight.bright() > FTINY {
                rays.push(r);
            }
        }
        rays
    }
}
