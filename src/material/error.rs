//! `MaterialError`: why a primitive could not become a material, naming the primitive.

use crate::scene::{PrimType, Primitive};

/// Which primitive an error is about: `file:line: type "name"` (or without the position for
/// primitives read from a frozen octree).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PrimLabel(pub String);

impl PrimLabel {
    pub fn of(prim: &Primitive) -> PrimLabel {
        let at = match &prim.pos {
            Some(pos) => format!("{pos}: "),
            None => String::new(),
        };
        PrimLabel(format!("{at}{} \"{}\"", prim.kind, prim.name))
    }
}

impl std::fmt::Display for PrimLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// Wrong number or value of arguments; `expected` says what RADIANCE wants.
    #[error("{prim}: {problem}; expected {expected}")]
    BadArguments {
        prim: PrimLabel,
        problem: String,
        expected: &'static str,
    },
    /// A string argument names a modifier that is not defined before this primitive.
    #[error("{prim}: undefined modifier \"{name}\"")]
    UndefinedModifier { prim: PrimLabel, name: String },
    /// A RADIANCE material type this build cannot shade yet.
    #[error("{prim}: material type {kind} is not yet supported")]
    NotYetSupported { prim: PrimLabel, kind: PrimType },
    /// A programmable material's function or data file cannot be loaded or compiled.
    #[error("{prim}: {message}")]
    Function { prim: PrimLabel, message: String },
    /// A programmable material's expression names something we do not define (such as
    /// RADIANCE's BSDF-frame variables `Idx` and `Ldx()`), or its file is missing: its
    /// surfaces are left out.
    #[error("{prim}: {message}")]
    FunctionUnsupported { prim: PrimLabel, message: String },
    /// The primitive is a surface, pattern, texture or mixture, not a material.
    #[error("{prim}: not a material (it is a {class})")]
    NotAMaterial {
        prim: PrimLabel,
        class: &'static str,
    },
}
