//! `plastic2`, `metal2` and `trans2`: RADIANCE's anisotropic Ward materials (its `m_aniso`),
//! in both directions. The highlight is an elliptical Gaussian whose axes follow the
//! orientation vector `ux uy uz` projected onto the surface: `v = n x up`, `u = v x n`
//! (RADIANCE's rule); an orientation parallel to the normal disables the specular parts.

use super::args::ArgCheck;
use super::color::Rgb;
use super::diffuse::DiffuseTerms;
use super::frame::{Oriented, ShadingFrame, FTINY};
use super::scatter::{
    roulette, Medium, PhotonOutcome, PhotonPath, PhotonScatter, ShadeParams, SpecularRay,
};
use super::ward::{sample_lobe, WardLobe};
use super::MaterialError;
use crate::scene::{PrimType, Primitive};
use crate::transform::Transform;
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnisoKind {
    Plastic2,
    Metal2,
    Trans2,
}

/// Where the anisotropy orientation comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Orientation {
    /// Three numbers and no function file: known now (transform arguments applied).
    Constant(DVec3),
    /// Expressions in a function file: the caller evaluates them per hit and passes the
    /// world-space vector in [`ShadingFrame::orientation`]. `transform` are the trailing
    /// transform arguments RADIANCE applies to the result.
    Expressions {
        exprs: [String; 3],
        funcfile: String,
        transform: Vec<String>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Aniso {
    pub kind: AnisoKind,
    pub color: Rgb,
    pub spec: f64,
    pub u_rough: f64,
    pub v_rough: f64,
    pub trans: f64,
    pub tspec: f64,
    pub orientation: Orientation,
}

/// A hit prepared for shading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnisoShade {
    pub o: Oriented,
    pub mcolor: Rgb,
    pub scolor: Rgb,
    pub rspec: f64,
    pub rdiff: f64,
    pub trans: f64,
    pub tspec: f64,
    pub tdiff: f64,
    pub flat: bool,
    pub refl_below: bool,
    pub trans_below: bool,
    pub prdir: DVec3,
    /// The oriented lobe; `None` when the orientation is unusable (RADIANCE's bad u).
    pub lobe: Option<WardLobe>,
}

impl Aniso {
    pub fn parse(prim: &Primitive) -> Result<Aniso, MaterialError> {
        let (kind, expected, nreal) = match prim.kind {
            PrimType::Plastic2 => (AnisoKind::Plastic2, "4+ strings: ux uy uz funcfile [transform], 0 ints, 6 reals: red green blue spec urough vrough", 6),
            PrimType::Metal2 => (AnisoKind::Metal2, "4+ strings: ux uy uz funcfile [transform], 0 ints, 6 reals: red green blue spec urough vrough", 6),
            _ => (AnisoKind::Trans2, "4+ strings: ux uy uz funcfile [transform], 0 ints, 8 reals: red green blue spec urough vrough trans tspec", 8),
        };
        let check = ArgCheck::new(prim, expected);
        let s = check.strings(4, usize::MAX)?;
        check.no_ints()?;
        let r = check.reals(&[nreal])?;
        if r[4] < FTINY || r[5] <= FTINY {
            return Err(check.error(format!("roughness too small ({} {})", r[4], r[5])));
        }
        let numbers: Option<Vec<f64>> = s[..3].iter().map(|x| x.parse::<f64>().ok()).collect();
        let orientation = match numbers {
            Some(v) if s[3] == "." => {
                let xf = Transform::from_args(&s[4..])
                    .map_err(|e| check.error(format!("bad transform: {e}")))?;
                Orientation::Constant(xf.vector(DVec3::new(v[0], v[1], v[2])))
            }
            _ => Orientation::Expressions {
                exprs: [s[0].clone(), s[1].clone(), s[2].clone()],
                funcfile: s[3].clone(),
                transform: s[4..].to_vec(),
            },
        };
        let (trans, tspec) = if kind == AnisoKind::Trans2 {
            (r[6], r[7])
        } else {
            (0.0, 0.0)
        };
        Ok(Aniso {
            kind,
            color: Rgb::from_slice(r),
            spec: r[3],
            u_rough: r[4],
            v_rough: r[5],
            trans,
            tspec,
            orientation,
        })
    }

    fn transmits(&self) -> bool {
        self.kind == AnisoKind::Trans2
    }

    /// Prepares a hit; `None` when the back face is invisible.
    pub fn shade(&self, frame: &ShadingFrame, params: &ShadeParams) -> Option<AnisoShade> {
        if !frame.front() && !params.backface_visible && !self.transmits() {
            return None;
        }
        Some(self.prepare(frame, params))
    }

    fn prepare(&self, frame: &ShadingFrame, params: &ShadeParams) -> AnisoShade {
        let mut o = frame.oriented(true);
        o.pdot = o.pdot.max(0.001);
        let mcolor = self.color * frame.pattern;
        let rspec = self.spec;
        let scolor = if rspec <= FTINY {
            Rgb::BLACK
        } else if self.kind == AnisoKind::Metal2 {
            mcolor * rspec
        } else {
            Rgb::gray(rspec)
        };
        let (trans, tspec, tdiff) = if self.transmits() {
            let t = self.trans * (1.0 - rspec);
            let ts = t * self.tspec;
            (t, ts, t - ts)
        } else {
            (0.0, 0.0, 0.0)
        };
        let up = match (&self.orientation, frame.orientation) {
            (_, Some(up)) => Some(up),
            (Orientation::Constant(up), None) => Some(*up),
            (Orientation::Expressions { .. }, None) => None,
        };
        let lobe = up.and_then(|up| {
            let v = o.pnorm.cross(up);
            let len = v.length();
            (len > 0.0 && len.is_finite()).then(|| {
                let v = v / len;
                WardLobe {
                    n: o.pnorm,
                    u: v.cross(o.pnorm),
                    v,
                    au2: self.u_rough * self.u_rough,
                    av2: self.v_rough * self.v_rough,
                }
            })
        });
        AnisoShade {
            o,
            mcolor,
            scolor,
            rspec,
            rdiff: 1.0 - trans - rspec,
            trans,
            tspec,
            tdiff,
            flat: frame.flat,
            refl_below: params.spec_threshold >= rspec - FTINY,
            trans_below: params.spec_threshold >= tspec - FTINY,
            prdir: o.transmitted_dir(),
            lobe,
        }
    }

    /// The photon map's scattering (RADIANCE `anisoPhotonScatter`).
    pub fn scatter_photon<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        params: &ShadeParams,
        rng: &mut R,
    ) -> PhotonScatter {
        if !frame.front() && !params.backface_visible && !self.transmits() {
            return PhotonScatter::absorbed();
        }
        let s = self.prepare(frame, params);
        let d = s.diffuse_terms();
        let (weights, store) = d.photon_weights(s.tspec);
        let outcome = match roulette(rng.gen(), &weights) {
            None => PhotonOutcome::Absorbed,
            Some(0) => match s.lobe.and_then(|l| {
                l.sample_reflection(s.o.dir, s.o.ron, s.o.rod, rng.gen(), 1.0 - rng.gen::<f64>())
            }) {
                Some((dir, adj)) => PhotonOutcome::Scattered {
                    dir,
                    flux: s.scolor.normalized_to_avg() * adj,
                    path: PhotonPath::SpecularReflection,
                    medium: Medium::Inherit,
                },
                None => PhotonOutcome::Absorbed,
            },
            Some(1) => match s.lobe.and_then(|l| {
                l.sample_transmission(s.prdir, s.o.ron, rng.gen(), 1.0 - rng.gen::<f64>())
            }) {
                Some(dir) => PhotonOutcome::Scattered {
                    dir,
                    flux: s.mcolor.normalized_to_avg(),
                    path: PhotonPath::SpecularTransmission,
                    medium: Medium::Inherit,
                },
                None => PhotonOutcome::Absorbed,
            },
            Some(2) => d.diffuse_photon(false, rng),
            Some(_) => d.diffuse_photon(true, rng),
        };
        PhotonScatter { store, outcome }
    }
}

impl AnisoShade {
    pub fn diffuse_reflectance(&self) -> Rgb {
        self.mcolor * self.rdiff.max(0.0)
    }

    /// RADIANCE's direct-light coefficient (its `diraniso`) for a source in unit direction
    /// `light` of solid angle `omega`.
    pub fn eval(&self, light: DVec3, omega: f64) -> Rgb {
        let mut out = Rgb::BLACK;
        let n = self.o.pnorm;
        let ldot = n.dot(light);
        if (ldot < 0.0 && self.trans <= FTINY) || (ldot >= 0.0 && self.trans >= 1.0 - FTINY) {
            return out;
        }
        if ldot > FTINY && self.rdiff > FTINY {
            out += self.mcolor * (ldot * omega * self.rdiff / PI);
        }
        if let (true, Some(lobe)) = (ldot > FTINY && self.rspec > FTINY, self.lobe) {
            let widen = if self.flat { omega * 0.25 / PI } else { 0.0 };
            let f = lobe.reflection(self.o.dir, light, widen);
            if f > FTINY {
                out += self.scolor * (f * omega);
            }
        }
        if ldot < -FTINY && self.tdiff > FTINY {
            out += self.mcolor * (-ldot * omega * self.tdiff / PI);
        }
        if let (true, Some(lobe)) = (ldot < -FTINY && self.tspec > FTINY, self.lobe) {
            let au2 = lobe.au2 + omega / PI;
            let av2 = lobe.av2 + omega / PI;
            let h = light - self.prdir;
            let hh = h.dot(h);
            let mut e = 0.0;
            if hh > FTINY * FTINY {
                let hn = h.dot(n);
                let sin2 = 1.0 - hn * hn / hh;
                if sin2 > FTINY * FTINY {
                    e = (h.dot(lobe.u).powi(2) / au2 + h.dot(lobe.v).powi(2) / av2) / sin2;
                }
            }
            let g = (-e).exp() / PI * (-ldot / (self.o.pdot * au2 * av2)).sqrt();
            if g > FTINY {
                out += self.mcolor * (g * self.tspec * omega);
            }
        }
        out
    }

    /// Sampled rays of the rough lobes above `-st` (see `NormalShade::push_specular_rays`).
    pub fn specular_rays<R: Rng + ?Sized>(
        &self,
        params: &ShadeParams,
        ray_weight: f64,
        rng: &mut R,
    ) -> Vec<SpecularRay> {
        let mut rays = Vec::new();
        let Some(lobe) = self.lobe else {
            return rays;
        };
        let tcoef = self.mcolor * self.tspec;
        sample_lobe(
            &lobe,
            &self.o,
            (self.rspec > FTINY && !self.refl_below).then_some(self.scolor),
            (self.tspec > FTINY && !self.trans_below).then_some((tcoef, self.prdir)),
            params,
            ray_weight,
            rng,
            |r| rays.push(r),
        );
        rays
    }

    pub fn ambient(&self) -> super::AmbientLobes {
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
}
