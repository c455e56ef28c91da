//! Shared plumbing of the radphoton command-line programs: RADIANCE-style option parsing
//! ([`options`]) and the one error-reporting path every tool goes through ([`report`]).

pub mod bench;
pub mod genscene;
pub mod options;
pub mod perez;
pub mod photon_options;
pub mod progress_bar;
pub mod render_defaults;
pub mod render_options;
pub mod render_setup;
pub mod report;
pub mod skytime;
pub mod sun;

/// Every program allocates through mimalloc: the renderers' threads allocate and free
/// small buffers per ray and per hemisphere, which glibc's allocator serialises across
/// threads (its arenas' locks and consolidation showed as 3 % of a two-thread rpict).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
