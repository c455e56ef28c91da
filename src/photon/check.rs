//! The material check of the photon map manual (section 3.1): before any photon is traced,
//! a map that no material of the scene could ever receive photons for is an error, since
//! distribution would otherwise emit forever.

use super::MapRequest;
use crate::material::Material;
use crate::world::World;
use radphoton_storage::MapKind;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CheckError {
    #[error("no light sources in the scene: nothing emits photons")]
    NoSources,
    #[error("a {0} photon map was requested, but no material in the scene has a diffuse component to store photons on")]
    NoDiffuse(&'static str),
    #[error("a caustic photon map was requested, but no material in the scene has a specular component to start a caustic path")]
    NoSpecular,
    #[error("a volume photon map was requested, but the scene has no mist and there is no global medium (-me)")]
    Volume,
    #[error("contribution photon maps (-apC) are not yet supported")]
    Contribution,
    /// A programmable material (plasfunc .. BRTDfunc, the photon map manual's section 2.1;
    /// WGMDfunc, at which RADIANCE 6's mkpmap stops) or a light-redirecting prism1/prism2.
    #[error("{0}: this material type is currently not supported by the photon map")]
    Unsupported(String),
}

/// Checks the requested maps against the scene's materials.
pub fn materials(world: &World, requests: &[MapRequest]) -> Result<(), CheckError> {
    let mut diffuse = false;
    let mut specular = false;
    let mut unsupported = None;
    world.for_each_material(&mut |_, _, m| {
        diffuse |= m.has_diffuse();
        specular |= m.has_specular();
        if let Material::BrdfFunc(b) = m {
            unsupported.get_or_insert_with(|| b.compiled.code.label.clone());
        }
        if let Material::Wgmd(w) = m {
            unsupported.get_or_insert_with(|| w.compiled.code.label.clone());
        }
        // prism1/prism2: RADIANCE's mkpmap stops at the first photon that meets one.
        if let Material::Prism(p) = m {
            unsupported.get_or_insert_with(|| p.compiled.code.label.clone());
        }
    });
    if let Some(label) = unsupported {
        return Err(CheckError::Unsupported(label));
    }
    for r in requests {
        match r.kind {
            // Judged by `media`, which knows the global medium.
            MapKind::Volume => continue,
            MapKind::Caustic if !specular => return Err(CheckError::NoSpecular),
            _ => {}
        }
        if !diffuse {
            return Err(CheckError::NoDiffuse(r.kind.name()));
        }
    }
    if world.sources.is_empty() && crate::source::photon_emitters(world).is_empty() {
        return Err(CheckError::NoSources);
    }
    Ok(())
}

/// A volume map needs somewhere to store: a mist in the scene or the global medium.
pub fn media(
    world: &World,
    requests: &[MapRequest],
    global: &crate::render::params::MediumParams,
) -> Result<(), CheckError> {
    let wants_volume = requests.iter().any(|r| r.kind == MapKind::Volume);
    if wants_volume && super::volume::VolumeTracing::new(world, global).is_none() {
        return Err(CheckError::Volume);
    }
    Ok(())
}
