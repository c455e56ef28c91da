//! RADIANCE's programmable materials for the renderer (backward direction only: the photon
//! map does not support them, its manual's section 2.1, and mkpmap's check refuses them):
//! `plasfunc`, `metfunc`, `transfunc` and their data-file forms `plasdata`, `metdata`,
//! `transdata` (RADIANCE's `m_brdf2`), parsed here, and `BRTDfunc` (`m_brdf`), parsed in
//! `brdf_brtd.rs`. Both prepare the same [`BrdfShade`].
//!
//! Semantics, as RADIANCE:
//! * The function (or data value passed through the function) is the non-diffuse BRDF
//!   toward a light source, called with the light direction in function coordinates and
//!   its solid angle (`f(lx, ly, lz, omega)`; data functions get the data value first). It
//!   serves the direct calculation only: no specular rays are spawned, and the ambient
//!   sees the whole reflectance `colour (1 - trans)` (and `colour trans` from behind) as
//!   diffuse.
//! * Reflectances: `spec` specular (no Fresnel rise), `trans t (1 - spec)` of which
//!   `tspec` is non-diffuse, the rest diffuse; metfunc's and transfunc's function values
//!   take the material colour, plasfunc's stay white.
//! * Back faces: opaque types let rays through unless `-bv`; the surface is then turned
//!   toward the ray, and so are the normal and `Rdot` the functions see.
//! * Functions see the ray variables plus `NxP NyP NzP` (perturbed normal), `RdotP` and
//!   `CrP CgP CbP` (material colour times pattern).
//! * A compute error (an evaluation failing or not finite) drops that term with a warning
//!   ([`brdf_program::errors`](super::brdf_program::errors)).
//!
//! `WGMDfunc` shares the function code (`brdf_program.rs`) but lives in `wgmd.rs`. Not
//! supported: the instance transform is not applied to function coordinates (functions
//! see world coordinates inside instances).

use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec3;

use super::args::ArgCheck;
use super::brdf_program::{errors, load_data, with_evaluator, BrdfCode, CodeError, HitVars, Point};
use super::color::Rgb;
use super::frame::{ShadingFrame, FTINY};
use super::scatter::{AmbientLobe, ShadeParams, SpecularRay};
use super::MaterialError;
use crate::func::data::DataFile;
use crate::func::ray::RayVars;
use crate::func::{EvalError, Handle};
use crate::scene::{PrimType, Primitive};
use std::f64::consts::PI;

/// Which programmable material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrdfKind {
    /// plasfunc, plasdata: white function values.
    Plastic,
    /// metfunc, metdata: function values take the material colour.
    Metal,
    /// transfunc, transdata: also transmitting; transmitted values take the colour.
    Trans,
    /// BRTDfunc: expressions for mirror and transmission coefficients, one function per
    /// channel, separate front, back and transmitted diffuse colours.
    Brtd,
}

/// How the non-diffuse value toward a light is computed.
#[derive(Debug)]
pub enum ValueFn {
    /// `func(lx, ly, lz, omega)`.
    Func(Handle),
    /// `func(data(coords(lx, ly, lz, omega)), lx, ly, lz, omega)`.
    Data {
        func: Handle,
        data: Arc<DataFile>,
        coords: Vec<Handle>,
    },
    /// BRTDfunc: one value per channel.
    Channels([Channel; 3]),
}

/// One channel of BRTDfunc's function value.
#[derive(Debug)]
pub enum Channel {
    /// RADIANCE's `0`: no directional part.
    Zero,
    /// The same function as an earlier channel: its value.
    Same(usize),
    Func(Handle),
}

/// A material's compiled code and what to evaluate in it (see `brdf_program.rs` for why it
/// is `'static`).
#[derive(Debug)]
pub struct Compiled {
    pub code: BrdfCode,
    pub value: ValueFn,
    /// BRTDfunc's reflection (r g b) and transmission (r g b) coefficient expressions.
    pub coefficients: Option<[Handle; 6]>,
}

impl PartialEq for Compiled {
    /// The same compiled material (code is never compared by content).
    fn eq(&self, other: &Compiled) -> bool {
        std::ptr::eq(self, other)
    }
}

/// A parsed programmable material.
#[derive(Clone, Debug, PartialEq)]
pub struct BrdfFunc {
    pub kind: BrdfKind,
    /// Material colour (plasfunc .. transdata).
    pub color: Rgb,
    pub spec: f64,
    pub trans: f64,
    pub tspec: f64,
    /// BRTDfunc's diffuse colours: front reflection, back reflection, transmission.
    pub diffuse: [Rgb; 3],
    pub compiled: &'static Compiled,
}

/// A hit prepared for shading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfShade {
    pub compiled: &'static Compiled,
    pub kind: BrdfKind,
    pub vars: HitVars,
    pub pnorm: DVec3,
    pub mcolor: Rgb,
    pub rdiff: Rgb,
    pub tdiff: Rgb,
    pub rspec: f64,
    pub trans: f64,
    pub tspec: f64,
    pub lobes: [Option<AmbientLobe>; 2],
    pub rays: [Option<SpecularRay>; 2],
    pub direct: bool,
}

/// A label for messages: `plasfunc "name"`.
pub(super) fn label(prim: &Primitive) -> String {
    format!("{} \"{}\"", prim.kind, prim.name)
}

/// An expression or name that does not resolve: the surfaces are left out (see
/// [`MaterialError::FunctionUnsupported`]).
pub(super) fn name_error(prim: &Primitive, e: impl std::fmt::Display) -> MaterialError {
    MaterialError::FunctionUnsupported {
        prim: super::PrimLabel::of(prim),
        message: format!("{e} (not yet supported)"),
    }
}

/// A function or data file that cannot be used. A missing file leaves the surfaces out
/// with a warning (RADIANCE stops; the peer suite's copy lacks some data files); a file
/// that does not parse is an error.
pub(super) fn code_error(prim: &Primitive, e: CodeError) -> MaterialError {
    let prim = super::PrimLabel::of(prim);
    match e {
        CodeError::NotFound(_) => MaterialError::FunctionUnsupported {
            prim,
            message: e.to_string(),
        },
        e => MaterialError::Function {
            prim,
            message: e.to_string(),
        },
    }
}

impl BrdfFunc {
    /// Parses any of the seven types, loading function and data files through `search`
    /// (then RAYPATH and radphoton's lib/).
    pub fn parse(prim: &Primitive, search: &[PathBuf]) -> Result<BrdfFunc, MaterialError> {
        use PrimType as T;
        let (kind, data) = match prim.kind {
            T::PlasFunc => (BrdfKind::Plastic, false),
            T::MetFunc => (BrdfKind::Metal, false),
            T::TransFunc => (BrdfKind::Trans, false),
            T::PlasData => (BrdfKind::Plastic, true),
            T::MetData => (BrdfKind::Metal, true),
            T::TransData => (BrdfKind::Trans, true),
            _ => return super::brdf_brtd::parse(prim, search),
        };
        let expected = match (kind, data) {
            (BrdfKind::Trans, false) => {
                "2+ strings: func funcfile [transform]; 0 ints; 6+ reals: red green blue spec trans tspec [A7 ..]"
            }
            (BrdfKind::Trans, true) => {
                "4+ strings: func datafile funcfile v0 .. [transform]; 0 ints; 6+ reals: red green blue spec trans tspec [A7 ..]"
            }
            (_, false) => {
                "2+ strings: func funcfile [transform]; 0 ints; 4+ reals: red green blue spec [A5 ..]"
            }
            (_, true) => {
                "4+ strings: func datafile funcfile v0 .. [transform]; 0 ints; 4+ reals: red green blue spec [A5 ..]"
            }
        };
        let check = ArgCheck::new(prim, expected);
        let strings = check.strings(if data { 4 } else { 2 }, usize::MAX)?;
        check.no_ints()?;
        let min_reals = if kind == BrdfKind::Trans { 6 } else { 4 };
        let n = prim.args.reals.len();
        let r = check.reals(&[n.max(min_reals)])?;
        let (trans, tspec) = if kind == BrdfKind::Trans {
            (r[4], r[5])
        } else {
            (0.0, 0.0)
        };
        let compiled = if data {
            let table = load_data(search, &strings[1]).map_err(|e| code_error(prim, e))?;
            let nd = table.dimensions();
            if strings.len() < 3 + nd {
                return Err(check.error(format!(
                    "{} string arguments for a {nd}-dimensional data file",
                    strings.len()
                )));
            }
            let code = BrdfCode::compile(search, &strings[2], strings, 3 + nd, r, label(prim))
                .map_err(|e| code_error(prim, e))?;
            let func = code.handle(&strings[0]).map_err(|e| name_error(prim, e))?;
            let coords = strings[3..3 + nd]
                .iter()
                .map(|s| code.handle(s))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| name_error(prim, e))?;
            Compiled {
                code,
                value: ValueFn::Data {
                    func,
                    data: table,
                    coords,
                },
                coefficients: None,
            }
        } else {
            let code = BrdfCode::compile(search, &strings[1], strings, 2, r, label(prim))
                .map_err(|e| code_error(prim, e))?;
            let func = code.handle(&strings[0]).map_err(|e| name_error(prim, e))?;
            Compiled {
                code,
                value: ValueFn::Func(func),
                coefficients: None,
            }
        };
        Ok(BrdfFunc {
            kind,
            color: Rgb::from_slice(r),
            spec: r[3],
            trans,
            tspec,
            diffuse: [Rgb::BLACK; 3],
            compiled: Box::leak(Box::new(compiled)),
        })
    }

    /// Prepares a hit described by `frame` and, for the functions, `ray`; `None` when the
    /// back face is invisible (the ray passes through).
    pub fn shade(
        &self,
        frame: &ShadingFrame,
        params: &ShadeParams,
        ray: &RayVars,
    ) -> Option<BrdfShade> {
        if self.kind == BrdfKind::Brtd {
            return Some(super::brdf_brtd::shade(self, frame, ray));
        }
        if !frame.front() && !params.backface_visible && self.kind != BrdfKind::Trans {
            return None;
        }
        let o = frame.oriented(true);
        let mut ray = *ray;
        if o.flipped {
            ray.normal = -ray.normal;
            ray.rdot = -ray.rdot;
        }
        let mcolor = self.color * frame.pattern;
        let rspec = self.spec;
        let (trans, tspec) = if self.kind == BrdfKind::Trans {
            let t = self.trans * (1.0 - rspec);
            (t, t * self.tspec)
        } else {
            (0.0, 0.0)
        };
        let mut lobes = [None, None];
        if trans < 1.0 - FTINY {
            lobes[0] = Some(AmbientLobe {
                weight: mcolor * (1.0 - trans),
                normal: o.pnorm,
                transmitted: false,
            });
        }
        if trans > FTINY {
            lobes[1] = Some(AmbientLobe {
                weight: mcolor * trans,
                normal: -o.pnorm,
                transmitted: true,
            });
        }
        Some(BrdfShade {
            compiled: self.compiled,
            kind: self.kind,
            vars: HitVars::new(&self.compiled.code, ray, o.pnorm, o.pdot, mcolor),
            pnorm: o.pnorm,
            mcolor,
            rdiff: mcolor * (1.0 - trans - rspec),
            tdiff: mcolor * (trans - tspec),
            rspec,
            trans,
            tspec,
            lobes,
            rays: [None, None],
            direct: true,
        })
    }

    /// Diffuse reflectance at normal incidence without patterns (estimates).
    pub fn diffuse_reflectance(&self) -> Rgb {
        match self.kind {
            BrdfKind::Brtd => self.diffuse[0],
            _ => {
                let t = self.trans * (1.0 - self.spec);
                self.color * (1.0 - t - self.spec).max(0.0)
            }
        }
    }
}

impl BrdfShade {
    /// The direct-light coefficient toward unit direction `light` of solid angle `omega`
    /// (RADIANCE's `dirbrdf`): diffuse parts plus the function's value.
    pub fn eval(&self, light: DVec3, omega: f64) -> Rgb {
        let mut out = Rgb::BLACK;
        let ldot = self.pnorm.dot(light);
        if ldot.abs() <= FTINY {
            return out;
        }
        let wrong_side = if ldot < 0.0 {
            self.trans <= FTINY
        } else {
            self.trans >= 1.0 - FTINY
        };
        if wrong_side {
            return out;
        }
        let diffuse = if ldot > 0.0 { self.rdiff } else { self.tdiff };
        out += diffuse * (ldot.abs() * omega / PI);
        let spec = if ldot > 0.0 { self.rspec } else { self.tspec };
        if spec <= FTINY {
            return out;
        }
        let Some(mut value) = self.function_value(light, omega) else {
            return out;
        };
        let grey = match self.kind {
            BrdfKind::Brtd => value.bright(),
            _ => value.r,
        };
        if grey <= FTINY {
            return out;
        }
        let coloured = match self.kind {
            BrdfKind::Metal => ldot > 0.0,
            BrdfKind::Trans => ldot < 0.0,
            _ => false,
        };
        if coloured {
            value *= self.mcolor;
        }
        out + value * (ldot.abs() * omega * spec)
    }

    /// The function's value toward `light` (`None` after a compute error).
    fn function_value(&self, light: DVec3, omega: f64) -> Option<Rgb> {
        let c = self.compiled;
        let l = c.code.local_direction(light);
        let args = [l.x, l.y, l.z, omega];
        let result = with_evaluator(&c.code, &self.vars, |p| value_at(p, &c.value, &args));
        match result {
            Ok(v) => Some(v),
            Err(e) => {
                errors::record(&c.code.label, &e);
                None
            }
        }
    }

    pub fn wants_direct(&self) -> bool {
        self.direct
    }

    pub fn ambient(&self) -> Vec<AmbientLobe> {
        self.lobes.iter().flatten().copied().collect()
    }

    pub fn specular_rays(&self) -> Vec<SpecularRay> {
        self.rays.iter().flatten().copied().collect()
    }

    pub fn diffuse_reflectance(&self) -> Rgb {
        self.rdiff
    }
}

fn value_at(p: &mut Point<'_>, f: &ValueFn, args: &[f64; 4]) -> Result<Rgb, EvalError> {
    match f {
        ValueFn::Func(h) => Ok(Rgb::gray(p.call(h, args)?)),
        ValueFn::Data { func, data, coords } => {
            let mut pt = [0.0; crate::func::data::MAX_DIMENSIONS];
            for (x, h) in pt.iter_mut().zip(coords) {
                *x = p.call(h, args)?;
            }
            let d = data.interpolate(&pt[..coords.len()]);
            let with_value = [d, args[0], args[1], args[2], args[3]];
            Ok(Rgb::gray(p.call(func, &with_value)?))
        }
        ValueFn::Channels(ch) => {
            let mut v = [0.0; 3];
            for i in 0..3 {
                v[i] = match &ch[i] {
                    Channel::Zero => 0.0,
                    Channel::Same(j) => v[*j],
                    Channel::Func(h) => p.call(h, args)?,
                };
            }
            Ok(Rgb::new(v[0], v[1], v[2]))
        }
    }
}
