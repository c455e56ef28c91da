//! `dielectric` and `interface`: a refracting boundary with exact Fresnel reflection (RADIANCE
//! `m_dielectric`). The index of a dielectric varies with wavelength by its Hartmann constant
//! (evaluated at RADIANCE's 500 nm); an interface separates two dielectrics. Inside, light is
//! attenuated per unit length by the transmission coefficients; that medium is reported to
//! the caller, which applies it along the ray.

use super::args::ArgCheck;
use super::color::Rgb;
use super::frame::{ShadingFrame, FTINY};
use super::scatter::{Medium, PhotonOutcome, PhotonPath, PhotonScatter, SpawnKind, SpecularRay};
use super::MaterialError;
use crate::scene::{PrimType, Primitive};
use rand::Rng;

/// The wavelength (nm) at which RADIANCE evaluates the Hartmann dispersion term.
const HARTMANN_LAMBDA: f64 = 500.0;

/// Unpolarised Fresnel reflectance of a boundary, for incidence cosine `cos1` and index ratio
/// `eta = n_incident / n_transmitted`; `None` under total internal reflection, else the
/// reflectance and the refracted cosine.
pub fn fresnel_dielectric(cos1: f64, eta: f64) -> Option<(f64, f64)> {
    let d2 = 1.0 - eta * eta * (1.0 - cos1 * cos1);
    if d2 < FTINY {
        return None;
    }
    let cos2 = d2.sqrt();
    let rs = (cos1 - eta * cos2) / (cos1 + eta * cos2);
    let rp = (1.0 / cos1 - eta / cos2) / (1.0 / cos1 + eta / cos2);
    Some((0.5 * (rs * rs + rp * rp), cos2))
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// Transmission per unit length inside.
    pub inside: Rgb,
    /// Index inside.
    pub inside_index: f64,
    /// For an interface: transmission per unit length and index outside.
    pub outside: Option<(Rgb, f64)>,
}

/// A hit prepared for shading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricShade {
    /// The medium the incoming ray travelled through, if this surface defines it.
    pub incident_medium: Option<Medium>,
    pub reflected: SpecularRay,
    /// `None` under total internal reflection.
    pub refracted: Option<SpecularRay>,
    pub reflectance: f64,
}

fn extinction(trans: Rgb) -> Rgb {
    // -ln of the per-length transmission, with RADIANCE's clamps.
    trans.map(|t| {
        if t < 1e-40 {
            100.0
        } else if t >= 1.0 {
            0.0
        } else {
            -t.ln()
        }
    })
}

impl Dielectric {
    pub fn parse(prim: &Primitive) -> Result<Dielectric, MaterialError> {
        let interface = prim.kind == PrimType::Interface;
        let expected = if interface {
            "0 strings, 0 ints, 8 reals: rtn1 gtn1 btn1 n1 rtn2 gtn2 btn2 n2"
        } else {
            "0 strings, 0 ints, 5 reals: rtn gtn btn n hc"
        };
        let check = ArgCheck::new(prim, expected);
        check.strings(0, 0)?;
        check.no_ints()?;
        let r = check.reals(if interface { &[8] } else { &[5] })?;
        let d = if interface {
            Dielectric {
                inside: Rgb::from_slice(r),
                inside_index: r[3],
                outside: Some((Rgb::from_slice(&r[4..]), r[7])),
            }
        } else {
            Dielectric {
                inside: Rgb::from_slice(r),
                inside_index: r[3] + r[4] / HARTMANN_LAMBDA,
                outside: None,
            }
        };
        let n_out = d.outside.map_or(1.0, |o| o.1);
        if d.inside_index <= 0.0 || n_out <= 0.0 {
            return Err(check.error("a refractive index is not positive"));
        }
        Ok(d)
    }

    /// Index ratio inside / outside.
    pub fn ratio(&self) -> f64 {
        self.inside_index / self.outside.map_or(1.0, |o| o.1)
    }

    pub fn shade(&self, frame: &ShadingFrame) -> DielectricShade {
        let o = frame.oriented(false);
        let (mut n, mut cos1) = (o.pnorm, o.pdot);
        let mut sign = 1.0;
        let mut eta = self.ratio();
        let inside_ext = Medium::Absorbing(extinction(self.inside * frame.pattern));
        let outside_ext = self
            .outside
            .map(|(t, _)| Medium::Absorbing(extinction(t * frame.pattern)));
        let (incident, beyond) = if cos1 < 0.0 {
            // Leaving: the incoming ray crossed the inside.
            n = -n;
            cos1 = -cos1;
            sign = -1.0;
            (Some(inside_ext), outside_ext.unwrap_or(Medium::Global))
        } else {
            eta = 1.0 / eta;
            (outside_ext, inside_ext)
        };
        let true_n = o.ron * sign;
        let mut reflected = o.dir + n * (2.0 * cos1);
        if o.has_texture && reflected.dot(true_n) <= FTINY {
            reflected = o.dir + true_n * (2.0 * o.rod.abs());
        }
        let (refl, refracted) = match fresnel_dielectric(cos1, eta) {
            None => (1.0, None),
            Some((r, cos2)) => {
                let k = eta * cos1 - cos2;
                let mut dir = o.dir * eta + n * k;
                if o.has_texture && dir.dot(true_n) >= -FTINY {
                    dir = o.dir * eta + true_n * k;
                }
                // Radiance is compressed by the index ratio squared on the way in.
                let t = (1.0 - r) * eta * eta;
                (
                    r,
                    Some(SpecularRay {
                        dir: dir.normalize(),
                        weight: Rgb::gray(t),
                        adjust: 1.0,
                        kind: SpawnKind::Refracted,
                        medium: beyond,
                    }),
                )
            }
        };
        DielectricShade {
            incident_medium: incident,
            reflected: SpecularRay {
                dir: reflected.normalize(),
                weight: Rgb::gray(refl),
                adjust: 1.0,
                kind: SpawnKind::Reflected,
                medium: incident.unwrap_or(Medium::Inherit),
            },
            refracted,
            reflectance: refl,
        }
    }

    /// The photon map's dielectric: reflect with the Fresnel probability, else refract; flux
    /// unchanged (absorption is the medium's, along the path); never stored.
    pub fn scatter_photon<R: Rng + ?Sized>(
        &self,
        frame: &ShadingFrame,
        rng: &mut R,
    ) -> PhotonScatter {
        let s = self.shade(frame);
        let outcome = match s.refracted {
            Some(t) if rng.gen::<f64>() >= s.reflectance => PhotonOutcome::Scattered {
                dir: t.dir,
                flux: Rgb::WHITE,
                path: PhotonPath::Refraction,
                medium: t.medium,
            },
            _ => PhotonOutcome::Scattered {
                dir: s.reflected.dir,
                flux: Rgb::WHITE,
                path: PhotonPath::SpecularReflection,
                medium: s.incident_medium.unwrap_or(Medium::Inherit),
            },
        };
        PhotonScatter {
            store: false,
            outcome,
        }
    }
}

impl DielectricShade {
    pub fn rays(&self) -> Vec<SpecularRay> {
        let mut v: Vec<SpecularRay> = self.refracted.into_iter().collect();
        v.push(self.reflected);
        v
    }
}
