//! `antimatter`: a volume that subtracts itself from the listed modifiers (RADIANCE
//! `m_clip`). A ray entering it becomes blind to surfaces made of those modifiers until it
//! leaves; where it leaves into the regular volume, the first modifier shades the surface.
//! The caller keeps the ray's [`ClipSet`] and asks [`Antimatter::hit`] what to do.

use super::args::{index_in, last_modifier, ArgCheck};
use super::frame::ShadingFrame;
use super::MaterialError;
use crate::scene::{Modifier, ObjIndex, Primitive, Scene};

#[derive(Clone, Debug, PartialEq)]
pub struct Antimatter {
    /// The modifiers it subtracts (duplicates and `void` dropped).
    pub modifiers: Vec<ObjIndex>,
    /// The first modifier, which shades the surface from inside; `None` for `void` (the
    /// antimatter is invisible).
    pub shader: Option<ObjIndex>,
    /// Names not defined before this primitive: RADIANCE warns and ignores them (an undefined
    /// first name leaves the antimatter without a shader, as if it were `void`).
    pub unknown: Vec<String>,
}

/// The modifiers a ray is currently blind to.
#[derive(Debug, Default, Eq)]
pub struct ClipSet(pub Vec<ObjIndex>);

/// Cloned into every ray spawned; almost always empty, which `Vec::clone` would still take
/// its general path for.
impl Clone for ClipSet {
    fn clone(&self) -> ClipSet {
        if self.0.is_empty() {
            ClipSet(Vec::new())
        } else {
            ClipSet(self.0.clone())
        }
    }
}

/// Compared for every ray that is shaded; almost always both sets are empty, which the
/// derived comparison would still hand to `memcmp`.
impl PartialEq for ClipSet {
    fn eq(&self, other: &ClipSet) -> bool {
        self.0.len() == other.0.len() && (self.0.is_empty() || self.0 == other.0)
    }
}

impl ClipSet {
    pub fn contains(&self, m: ObjIndex) -> bool {
        self.0.contains(&m)
    }
}

/// What to do with a ray hitting antimatter.
#[derive(Clone, Debug, PartialEq)]
pub enum ClipAction {
    /// Continue straight on with this clip set.
    Continue(ClipSet),
    /// The ray is inside a subtracted volume and leaves it here: shade this surface with
    /// the given modifier, flipped to face the ray.
    ShadeWith(ObjIndex),
}

impl Antimatter {
    pub fn parse(prim: &Primitive, scene: &Scene) -> Result<Antimatter, MaterialError> {
        let check = ArgCheck::new(prim, "N >= 1 strings (modifier names), 0 ints, 0 reals");
        let names = check.strings(1, usize::MAX)?;
        check.no_ints()?;
        check.reals(&[0])?;
        let me = index_in(scene, prim);
        let mut out = Antimatter {
            modifiers: Vec::new(),
            shader: None,
            unknown: Vec::new(),
        };
        for (i, name) in names.iter().enumerate() {
            match last_modifier(scene, me, name) {
                Some(Modifier::Void) => {}
                Some(Modifier::Index(m)) => {
                    if i == 0 {
                        out.shader = Some(m);
                    }
                    if !out.modifiers.contains(&m) {
                        out.modifiers.push(m);
                    }
                }
                None => out.unknown.push(name.clone()),
            }
        }
        Ok(out)
    }

    /// A ray with clip set `clip` hits this antimatter. `inside` says whether the ray is
    /// inside a clipped volume: RADIANCE walks up the ray tree through non-reflected rays and
    /// counts their origins on surfaces made of [`Antimatter::modifiers`], plus one for each
    /// front-side hit, minus one for each back-side hit; inside means a positive count.
    pub fn hit(&self, frame: &ShadingFrame, clip: &ClipSet, inside: bool) -> ClipAction {
        let mut set = clip.clone();
        if frame.front() {
            for &m in &self.modifiers {
                if !set.contains(m) {
                    set.0.push(m);
                }
            }
        } else {
            set.0.retain(|m| !self.modifiers.contains(m));
        }
        match self.shader {
            Some(first) if inside => ClipAction::ShadeWith(first),
            _ => ClipAction::Continue(set),
        }
    }
}
