//! `BRTDfunc` (RADIANCE's `m_brdf`): the general programmable material. Its string
//! arguments are six coefficient expressions (mirror reflection r g b, straight
//! transmission r g b), three BRTD functions (one per channel) for the directional part
//! toward light sources, the function file and a transform; its reals the front and back
//! diffuse reflectances and the diffuse transmittance (then `A10 ..`).
//!
//! As RADIANCE: the mirror and transmitted rays carry the coefficient expressions' values
//! at the hit (the transmitted ray bent by `0.75` of a texture's perturbation); shadow rays
//! pass with the transmission coefficients; the ambient sees the diffuse colours (times the
//! pattern), the front or back reflectance by the side hit; the functions' values are not
//! coloured by the pattern; a channel function `0` contributes nothing, and a channel naming
//! the same function as an earlier one reuses its value. The functions see the unflipped
//! normal and `Rdot`, but `NxP NyP NzP` and `RdotP` face the ray.
//!
//! Departure: a shadow ray's transmission coefficients are evaluated without the hit point
//! (`Px Py Pz` read as zero), since shadow tests do not carry it to the material.

use std::path::PathBuf;

use super::args::ArgCheck;
use super::brdf::{
    code_error, label, name_error, BrdfFunc, BrdfKind, BrdfShade, Channel, Compiled, ValueFn,
};
use super::brdf_program::{errors, with_evaluator, BrdfCode, HitVars};
use super::color::Rgb;
use super::frame::{ShadingFrame, FTINY};
use super::scatter::{AmbientLobe, Medium, SpawnKind, SpecularRay};
use super::MaterialError;
use crate::func::ray::RayVars;
use crate::func::Handle;
use crate::scene::Primitive;

const EXPECTED: &str = "10+ strings: rrefl grefl brefl rtrns gtrns btrns rbrtd gbrtd bbrtd funcfile [transform]; 0 ints; 9+ reals: rdf gdf bdf rdb gdb bdb rdt gdt bdt [A10 ..]";

pub(super) fn parse(prim: &Primitive, search: &[PathBuf]) -> Result<BrdfFunc, MaterialError> {
    let check = ArgCheck::new(prim, EXPECTED);
    let s = check.strings(10, usize::MAX)?;
    check.no_ints()?;
    let n = prim.args.reals.len();
    let r = check.reals(&[n.max(9)])?;
    let code =
        BrdfCode::compile(search, &s[9], s, 10, r, label(prim)).map_err(|e| code_error(prim, e))?;
    let handle = |t: &str| code.handle(t).map_err(|e| name_error(prim, e));
    let mut coefficients: Vec<Handle> = Vec::with_capacity(6);
    for t in &s[..6] {
        coefficients.push(handle(t)?);
    }
    let channel = |i: usize| -> Result<Channel, MaterialError> {
        let t = &s[6 + i];
        if let Some(j) = (0..i).find(|&j| s[6 + j] == *t) {
            return Ok(Channel::Same(j));
        }
        if t.starts_with('0') {
            return Ok(Channel::Zero);
        }
        Ok(Channel::Func(handle(t)?))
    };
    let channels = [channel(0)?, channel(1)?, channel(2)?];
    let coefficients: [Handle; 6] = match coefficients.try_into() {
        Ok(c) => c,
        Err(_) => return Err(check.error("coefficient expressions")),
    };
    let compiled = Compiled {
        code,
        value: ValueFn::Channels(channels),
        coefficients: Some(coefficients),
    };
    Ok(BrdfFunc {
        kind: BrdfKind::Brtd,
        color: Rgb::WHITE,
        spec: 1.0,
        trans: 0.5,
        tspec: 1.0,
        diffuse: [
            Rgb::from_slice(&r[0..3]),
            Rgb::from_slice(&r[3..6]),
            Rgb::from_slice(&r[6..9]),
        ],
        compiled: Box::leak(Box::new(compiled)),
    })
}

/// The coefficient expressions `from .. from + 3` at a hit (`None` after a compute error).
fn coefficient(m: &BrdfFunc, vars: &HitVars, from: usize) -> Option<Rgb> {
    let c = m.compiled;
    let hs = c.coefficients.as_ref()?;
    let v = with_evaluator(&c.code, vars, |p| -> Result<Rgb, crate::func::EvalError> {
        Ok(Rgb::new(
            p.value(&hs[from])?,
            p.value(&hs[from + 1])?,
            p.value(&hs[from + 2])?,
        ))
    });
    match v {
        Ok(v) => Some(v),
        Err(e) => {
            errors::record(&c.code.label, &e);
            None
        }
    }
}

pub(super) fn shade(m: &BrdfFunc, frame: &ShadingFrame, ray: &RayVars) -> BrdfShade {
    let front = frame.rod() > 0.0;
    let o = frame.oriented(true);
    let mcolor = frame.pattern;
    let rdiff = if front { m.diffuse[0] } else { m.diffuse[1] } * mcolor;
    let tdiff = m.diffuse[2] * mcolor;
    let vars = HitVars::new(&m.compiled.code, *ray, o.pnorm, o.pdot, mcolor);
    let nonzero = |c: &Rgb| !c.is_black();
    let transmitted = coefficient(m, &vars, 3).filter(nonzero).map(|weight| {
        let mut dir = frame.dir;
        if o.has_texture {
            let bent = frame.dir - o.pert * 0.75;
            // RADIANCE keeps the straight direction for an illegal perturbation.
            if bent.length_squared() > 0.0 {
                dir = bent.normalize();
            }
        }
        SpecularRay {
            dir,
            weight,
            adjust: 1.0,
            kind: SpawnKind::Transmitted,
            medium: Medium::Inherit,
        }
    });
    let reflected = coefficient(m, &vars, 0)
        .filter(nonzero)
        .map(|weight| SpecularRay {
            dir: (frame.dir + o.pnorm * (2.0 * o.pdot)).normalize(),
            weight,
            adjust: 1.0,
            kind: SpawnKind::Reflected,
            medium: Medium::Inherit,
        });
    let has_refl = rdiff.bright() > FTINY;
    let has_trans = tdiff.bright() > FTINY;
    let lobes = [
        has_refl.then_some(AmbientLobe {
            weight: rdiff,
            normal: o.pnorm,
            transmitted: false,
        }),
        has_trans.then_some(AmbientLobe {
            weight: tdiff,
            normal: -o.pnorm,
            transmitted: true,
        }),
    ];
    let directional = match &m.compiled.value {
        ValueFn::Channels(ch) => !matches!(ch[0], Channel::Zero),
        _ => true,
    };
    BrdfShade {
        compiled: m.compiled,
        kind: BrdfKind::Brtd,
        vars,
        pnorm: o.pnorm,
        mcolor,
        rdiff,
        tdiff,
        rspec: m.spec,
        trans: m.trans,
        tspec: m.tspec,
        lobes,
        rays: [transmitted, reflected],
        direct: has_refl || has_trans || directional,
    }
}

/// What a shadow ray keeps through a BRTDfunc: its transmission coefficients.
pub(super) fn shadow_transmission(m: &BrdfFunc, frame: &ShadingFrame) -> Option<Rgb> {
    let o = frame.oriented(true);
    let ray = super::frame_ray_vars(frame);
    let vars = HitVars::new(&m.compiled.code, ray, o.pnorm, o.pdot, frame.pattern);
    coefficient(m, &vars, 3).filter(|c| !c.is_black())
}
