//! Integration tests: the command-line programs run on small scenes, as a user would.
//! (Registered as a test of the `radphoton-tools` package so the binaries are at hand.)

mod aft_and_flush;
mod bias;
mod brdf_materials;
mod caustic_analytic;
mod common;
mod contribution_maps;
mod direct_maps;
mod extremes;
mod focus_caustic;
mod gather;
mod gendaylit;
mod genrev;
mod illum_cal;
mod irrcache;
mod media;
mod mesh_tools;
mod mkpmap;
mod mkpmap_emission;
mod modifiers;
mod oconv;
mod peer_renders;
mod picture_tools;
mod pmapbench;
mod prism_material;
mod rcalc;
mod receivers;
mod render_core;
mod renderer_features;
mod rpict;
mod rtrace;
mod scene_errors;
mod storage_tools;
mod text_patterns;
mod wgmd_material;
