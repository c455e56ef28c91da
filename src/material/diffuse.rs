//! The diffuse terms the Ward-family materials share (plastic, metal, trans in `normal.rs`;
//! plastic2, metal2, trans2 in `aniso.rs`): the ambient lobes the renderer gathers and the
//! photon tracer's diffuse choices. Their specular parts differ; this part does not.

use super::color::Rgb;
use super::frame::{cosine_direction, FTINY};
use super::scatter::{AmbientLobe, Medium, PhotonOutcome, PhotonPath};
use glam::DVec3;
use rand::Rng;

/// The diffuse side of a prepared Ward-family shade.
pub(crate) struct DiffuseTerms {
    /// Material colour and specular colour.
    pub mcolor: Rgb,
    pub scolor: Rgb,
    /// Diffuse reflection, total transmission and diffuse transmission.
    pub rdiff: f64,
    pub trans: f64,
    pub tdiff: f64,
    /// Specular reflection / transmission at or below `-st`, folded into the ambient.
    pub refl_below: bool,
    pub trans_below: bool,
    /// The perturbed normal, on the side the ray came from.
    pub pnorm: DVec3,
}

impl DiffuseTerms {
    /// The indirect diffuse the renderer gathers: this side, and the far side for trans.
    /// Lobes below `-st` join the ambient, as RADIANCE folds them in.
    pub fn ambient_lobes(&self) -> super::AmbientLobes {
        let mut lobes = super::AmbientLobes::new();
        if self.rdiff > FTINY {
            let mut w = self.mcolor * self.rdiff;
            if self.refl_below {
                w += self.scolor;
            }
            lobes.push(AmbientLobe {
                weight: w,
                normal: self.pnorm,
                transmitted: false,
            });
        }
        if self.tdiff > FTINY {
            let t = if self.trans_below {
                self.trans
            } else {
                self.tdiff
            };
            lobes.push(AmbientLobe {
                weight: self.mcolor * t,
                normal: -self.pnorm,
                transmitted: true,
            });
        }
        lobes
    }

    /// The photon roulette's weights (specular reflection, specular transmission of
    /// `tspec`, diffuse reflection, diffuse transmission), and whether a photon arriving here
    /// is stored (the surface has a diffuse part).
    pub fn photon_weights(&self, tspec: f64) -> ([f64; 4], bool) {
        let avg = self.mcolor.avg();
        let weights = [
            self.scolor.avg(),
            avg * tspec,
            avg * self.rdiff.max(0.0),
            avg * self.tdiff,
        ];
        (weights, weights[2] > FTINY || weights[3] > FTINY)
    }

    /// A photon scattered diffusely: cosine-distributed about the normal, or about its
    /// opposite when `transmitted`.
    pub fn diffuse_photon<R: Rng + ?Sized>(&self, transmitted: bool, rng: &mut R) -> PhotonOutcome {
        let (normal, path) = if transmitted {
            (-self.pnorm, PhotonPath::DiffuseTransmission)
        } else {
            (self.pnorm, PhotonPath::DiffuseReflection)
        };
        PhotonOutcome::Scattered {
            dir: cosine_direction(normal, rng.gen(), rng.gen()),
            flux: self.mcolor.normalized_to_avg(),
            path,
            medium: Medium::Inherit,
        }
    }
}
