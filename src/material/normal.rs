//! `plastic`, `metal` and `trans`: RADIANCE's isotropic Ward materials (its `m_normal`), for
//! the renderer (direct value, specular rays, ambient lobes) and the photon tracer
//! (Russian roulette over the same components, as its photon map does).
//!
//! Components, as RADIANCE splits them: specular reflectance `rspec` (raised toward one at
//! grazing angles for smooth surfaces by its exponential Fresnel estimate), transmission
//! `trans = t (1 - rspec)` of which `tspec` is specular, and diffuse `1 - trans - rspec`.
//! Plastic highlights are white, metal ones take the material colour.

use super::args::ArgCheck;
use super::color::Rgb;
use super::diffuse::DiffuseTerms;
use super::frame::{cosine_direction, tangent_basis, Oriented, ShadingFrame, FTINY};
use super::scatter::{
    roulette, Medium, PhotonOutcome, PhotonPath, PhotonScatter, ShadeParams, SpawnKind, SpecularRay,
};
use super::ward::{sample_lobe, WardLobe};
use super::MaterialError;
use crate::scene::{PrimType, Primitive};
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

/// RADIANCE's estimate of the Fresnel rise of specular reflectance at grazing incidence.
pub fn fresnel_estimate(cos_i: f64) -> f64 {
    (-5.85 * cos_i).exp() - 0.002_879_899_16
}

/// Below this specularity RADIANCE does not apply the Fresnel estimate.
pub(super) const FRESNEL_THRESHOLD: f64 = 0.017_999;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalKind {
    Plastic,
    Metal,
    Trans,
}

/// A parsed plastic, metal or trans.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normal {
    pub kind: NormalKind,
    pub color: Rgb,
    pub spec: f64,
    pub rough: f64,
    /// Transmissivity and transmitted specularity (zero unless trans).
    pub trans: f64,
    pub tspec: f64,
}

/// A hit prepared for shading: RADIANCE's per-ray material data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalShade {
    pub o: Oriented,
    pub metal: bool,
    pub mcolor: Rgb,
    pub scolor: Rgb,
    pub alpha2: f64,
    pub rspec: f64,
    pub rdiff: f64,
    pub trans: f64,
    pub tspec: f64,
    pub tdiff: f64,
    /// Zero roughness: mirror-like specular, no lobe.
    pub pure: bool,
    pub flat: bool,
    /// Specular reflection / transmission at or below `-st`: given to the ambient instead.
    pub refl_below: bool,
    pub trans_below: bool,
    pub prdir: DVec3,
}

impl Normal {
    pub fn parse(prim: &Primitive) -> Result<Normal, MaterialError> {
        let (kind, expected) = match prim.kind {
            PrimType::Plastic => (
                NormalKind::Plastic,
                "0 strings, 0 ints, 5 reals: red green blue spec rough",
            ),
            PrimType::Metal => (
                NormalKind::Metal,
                "0 strings, 0 ints, 5 reals: red green blue spec rough",
            ),
            _ => (
                NormalKind::Trans,
                "0 strings, 0 ints, 7 reals: red green blue spec rough trans tspec",
            ),
        };
        let check = ArgCheck::new(prim, expected);
        check.strings(0, 0)?;
        check.no_ints()?;
        let r = check.reals(if kind == NormalKind::Trans {
            &[7]
        } else {
            &[5]
        })?;
        let (trans, tspec) = if kind == NormalKind::Trans {
            (r[5], r[6])
        } else {
            (0.0, 0.0)
        };
        Ok(Normal {
            kind,
            color: Rgb::from_slice(r),
            spec: r[3],
            rough: r[4],
            trans,
            tspec,
        })
    }

    fn transmits(&self) -> bool {
        self.kind == NormalKind::Trans
    }

    /// Whether the renderer shades this side (a back face only with `-bv` or transmission).
    pub(super) fn shows(&self, frame: &ShadingFrame, params: &ShadeParams) -> bool {
        frame.front() || params.backface_visible || self.transmits()
    }

    /// The common set-up; `fresnel_min` is the specularity above which the Fresnel estimate
    /// applies (the renderer's threshold; the photon map uses any nonzero specularity).
    #[inline]
    pub(super) fn prepare(
        &self,
        frame: &ShadingFrame,
        params: &ShadeParams,
        fresnel_min: f64,
    ) -> NormalShade {
        let o = frame.oriented(true);
        let mcolor = self.color * frame.pattern;
        let alpha2 = self.rough * self.rough;
        let pure = alpha2 <= FTINY;
        let mut o = o;
        o.pdot = o.pdot.max(0.001);
        let mut rspec = self.spec;
        let fest = if pure && rspec >= fresnel_min && rspec > FTINY {
            let f = fresnel_estimate(o.rod);
            rspec += f * (1.0 - rspec);
            f
        } else {
            0.0
        };
        let (trans, tspec, tdiff) = if self.transmits() {
            let t = self.trans * (1.0 - rspec);
            let ts = t * self.tspec;
            (t, ts, t - ts)
        } else {
            (0.0, 0.0, 0.0)
        };
        let scolor = if rspec <= FTINY {
            Rgb::BLACK
        } else if self.kind != NormalKind::Metal {
            Rgb::gray(rspec)
        } else if fest > FTINY {
            let d = rspec * (1.0 - fest);
            mcolor.map(|c| fest + c * d)
        } else {
            mcolor * rspec
        };
        NormalShade {
            o,
            metal: self.kind == NormalKind::Metal,
            mcolor,
            scolor,
            alpha2,
            rspec,
            rdiff: 1.0 - trans - rspec,
            trans,
            tspec,
            tdiff,
            pure,
            flat: frame.flat,
            refl_below: !pure && params.spec_threshold >= rspec - FTINY,
            trans_below: !pure && params.spec_threshold >= tspec - FTINY,
            prdir: o.transmitted_dir(),
        }
    }

    /// What a shadow ray sees: trans with a smooth specular part lets it through, tinted.
    pub fn shadow_transmission(&self, frame: &ShadingFrame) -> Option<Rgb> {
        if !self.transmits() {
            return None;
        }
        let s = self.prepare(frame, &ShadeParams::default(), FRESNEL_THRESHOLD);
        (s.pure && s.tspec > FTINY).then(|| s.mcolor * s.tspec)
    }

    /// The photon map's scattering (RADIANCE `normalPhotonScatter`).
    pub fn scatter_photon<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        params: &ShadeParams,
        rng: &mut R,
    ) -> PhotonScatter {
        if !frame.front() && !params.backface_visible && !self.transmits() {
            return PhotonScatter::absorbed();
        }
        if self.spec <= FTINY && !self.transmits() && !frame.has_texture() {
            return self.scatter_photon_diffuse(frame, rng);
        }
        self.scatter_photon_general(frame, params, rng)
    }

    /// [`Normal::scatter_photon`] for a surface that is diffuse only (no specularity, no
    /// transmission, no texture), the most common hit: the same arithmetic as the general
    /// path for the terms that are not zero there, so the same photons.
    fn scatter_photon_diffuse<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        rng: &mut R,
    ) -> PhotonScatter {
        let mcolor = self.color * frame.pattern;
        // The general path's diffuse weight: rdiff = 1 - trans - rspec with trans = 0; the
        // specular and transmission weights before it add exactly zero to the roulette.
        let rdiff = 1.0 - 0.0 - self.spec;
        let weight = mcolor.avg() * rdiff.max(0.0);
        let store = weight > FTINY;
        let xi = rng.gen::<f64>();
        // The roulette's `xi < acc` failing (the weight is never NaN after `max`).
        if xi >= weight.max(0.0) {
            return PhotonScatter {
                store,
                outcome: PhotonOutcome::Absorbed,
            };
        }
        // `oriented(true)` without texture: the normal turned toward the ray.
        let normal = if frame.rod() < 0.0 {
            -frame.normal
        } else {
            frame.normal
        };
        PhotonScatter {
            store,
            outcome: PhotonOutcome::Scattered {
                dir: cosine_direction(normal, rng.gen(), rng.gen()),
                flux: mcolor.normalized_to_avg(),
                path: PhotonPath::DiffuseReflection,
                medium: Medium::Inherit,
            },
        }
    }

    /// [`Normal::scatter_photon`] for any surface (crate-visible so tests can hold the
    /// diffuse fast path to it).
    pub(crate) fn scatter_photon_general<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        params: &ShadeParams,
        rng: &mut R,
    ) -> PhotonScatter {
        let s = self.prepare(frame, params, FTINY);
        let d = s.diffuse_terms();
        let (weights, store) = d.photon_weights(s.tspec);
        let xi = rng.gen::<f64>();
        let outcome = match roulette(xi, &weights) {
            None => PhotonOutcome::Absorbed,
            Some(0) => s.photon_reflection(rng),
            Some(1) => s.photon_transmission(rng),
            Some(2) => d.diffuse_photon(false, rng),
            Some(_) => d.diffuse_photon(true, rng),
        };
        PhotonScatter { store, outcome }
    }
}

impl NormalShade {
    fn lobe(&self) -> WardLobe {
        let (u, v) = tangent_basis(self.o.pnorm);
        WardLobe {
            n: self.o.pnorm,
            u,
            v,
            au2: self.alpha2,
            av2: self.alpha2,
        }
    }

    /// Nothing but mirror-like specular: no direct or ambient calculation.
    pub fn purely_specular(&self) -> bool {
        self.pure && self.rdiff <= FTINY && self.tdiff <= FTINY
    }

    /// Diffuse reflectance (material colour times the diffuse fraction).
    pub fn diffuse_reflectance(&self) -> Rgb {
        self.mcolor * self.rdiff.max(0.0)
    }

    /// RADIANCE's direct-light coefficient for a source in unit direction `light` of solid
    /// angle `omega`: multiply by the source radiance.
    pub fn eval(&self, light: DVec3, omega: f64) -> Rgb {
        let mut out = Rgb::BLACK;
        if self.purely_specular() {
            return out;
        }
        let n = self.o.pnorm;
        let ldot = n.dot(light);
        if (ldot < 0.0 && self.trans <= FTINY) || (ldot >= 0.0 && self.trans >= 1.0 - FTINY) {
            return out;
        }
        let (mut lrdiff, mut ltdiff) = (self.rdiff, self.tdiff);
        if self.pure && self.rspec >= FRESNEL_THRESHOLD && (lrdiff > FTINY || ltdiff > FTINY) {
            // The light's own Fresnel loss at its incidence angle.
            let keep = 1.0 - fresnel_estimate(ldot.abs());
            lrdiff *= keep;
            ltdiff *= keep;
        }
        if ldot > FTINY && lrdiff > FTINY {
            out += self.mcolor * (ldot * omega * lrdiff / PI);
        }
        if ldot > FTINY && self.rspec > FTINY && !self.pure {
            let widen = if self.flat { omega * 0.25 / PI } else { 0.0 };
            let f = self.lobe().reflection(self.o.dir, light, widen);
            if f > FTINY {
                out += self.scolor * (f * omega);
            }
        }
        if ldot < -FTINY && ltdiff > FTINY {
            out += self.mcolor * (-ldot * omega * ltdiff / PI);
        }
        if ldot < -FTINY && self.tspec > FTINY && !self.pure {
            let a2 = self.alpha2 + omega / PI;
            let g = ((2.0 * self.prdir.dot(light) - 2.0) / a2).exp() / (PI * a2);
            if g > FTINY {
                out += self.mcolor * (g * self.tspec * omega * (-ldot / self.o.pdot).sqrt());
            }
        }
        out
    }

    /// Appends the specular rays RADIANCE traces to `rays`: the mirror and straight-through
    /// rays of smooth surfaces, and samples of rough lobes above `-st` (`ray_weight` sizes
    /// `-ss` sampling). Each sample carries `colour * 2/(1 + cos_in/cos_out) / n`, unbiased
    /// for the lobe. Callers take them through [`super::Shade::push_specular_rays`].
    pub fn push_specular_rays<R: Rng + ?Sized>(
        &self,
        params: &ShadeParams,
        ray_weight: f64,
        rng: &mut R,
        rays: &mut super::SpecularRays,
    ) {
        let tcoef = self.mcolor * self.tspec;
        if self.tspec > FTINY && self.pure {
            rays.push(SpecularRay {
                dir: self.prdir,
                weight: tcoef,
                adjust: 1.0,
                kind: SpawnKind::Transmitted,
                medium: Medium::Inherit,
            });
        }
        if self.rspec > FTINY && self.pure {
            rays.push(SpecularRay {
                dir: self.o.mirror_dir(),
                weight: self.scolor,
                adjust: 1.0,
                kind: SpawnKind::Reflected,
                medium: Medium::Inherit,
            });
        }
        let reflects = self.rspec > FTINY && !self.refl_below;
        let transmits = self.tspec > FTINY && !self.trans_below;
        if !(self.purely_specular() || self.pure) && (reflects || transmits) {
            sample_lobe(
                &self.lobe(),
                &self.o,
                reflects.then_some(self.scolor),
                transmits.then_some((tcoef, self.prdir)),
                params,
                ray_weight,
                rng,
                |r| rays.push(r),
            );
        }
    }

    /// The indirect diffuse the renderer gathers: this side, and the far side for trans.
    /// Lobes below `-st` join the ambient, as RADIANCE folds them in.
    pub fn ambient(&self) -> super::AmbientLobes {
        if self.purely_specular() {
            return super::AmbientLobes::new();
        }
        self.diffuse_terms().ambient_lobes()
    }

    /// The diffuse terms shared with the other Ward-family shade ([`DiffuseTerms`]).
    fn diffuse_terms(&self) -> DiffuseTerms {
        DiffuseTerms {
            mcolor: self.mcolor,
            scolor: self.scolor,
            rdiff: self.rdiff,
            trans: self.trans,
            tdiff: self.tdiff,
            refl_below: self.refl_below,
            trans_below: self.trans_below,
            pnorm: self.o.pnorm,
        }
    }

    fn photon_reflection<R: Rng + ?Sized>(&self, rng: &mut R) -> PhotonOutcome {
        let flux = self.scolor.normalized_to_avg();
        if self.pure {
            return PhotonOutcome::Scattered {
                dir: self.o.mirror_dir(),
                flux,
                path: PhotonPath::SpecularReflection,
                medium: Medium::Inherit,
            };
        }
        // One trial: a sample below the horizon is absorbed, which keeps the estimate
        // unbiased for the lobe (RADIANCE retries instead).
        match self.lobe().sample_reflection(
            self.o.dir,
            self.o.ron,
            self.o.rod,
            rng.gen(),
            1.0 - rng.gen::<f64>(),
        ) {
            Some((dir, adj)) => PhotonOutcome::Scattered {
                dir,
                flux: flux * adj,
                path: PhotonPath::SpecularReflection,
                medium: Medium::Inherit,
            },
            None => PhotonOutcome::Absorbed,
        }
    }

    fn photon_transmission<R: Rng + ?Sized>(&self, rng: &mut R) -> PhotonOutcome {
        let flux = self.mcolor.normalized_to_avg();
        let dir = if self.pure {
            Some(self.prdir)
        } else {
            self.lobe().sample_transmission(
                self.prdir,
                self.o.ron,
                rng.gen(),
                1.0 - rng.gen::<f64>(),
            )
        };
        match dir {
            Some(dir) => PhotonOutcome::Scattered {
                dir,
                flux,
                path: PhotonPath::SpecularTransmission,
                medium: Medium::Inherit,
            },
            None => PhotonOutcome::Absorbed,
        }
    }
}
