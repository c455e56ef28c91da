//! Counting the rays the renderer traces, as RADIANCE's `nrays` does for `rpict -t`: every
//! ray sent into the scene (primary, shadow, ambient, specular, and each leg of a ray that
//! passes through a surface) counts once.
//!
//! The count is kept per thread (a plain thread-local integer, no atomic per ray) and read
//! in scopes: [`count_rays`] runs a piece of work and says how many rays it traced on the
//! calling thread. A driver wraps each work item (a pixel, an input ray) and keeps the
//! count with the item's result, so only committed work is counted and the total is the
//! same for any number of threads. Scopes nest without leaking into each other: a unit
//! that rayon runs on a thread while another unit waits there (work stealing) is counted
//! in its own scope only.

use std::cell::Cell;

thread_local! {
    /// Rays traced on this thread in the innermost open scope.
    static RAYS: Cell<u64> = const { Cell::new(0) };
}

/// Counts one ray sent into the scene (the tracer calls this beside each intersection
/// query it makes for a ray).
#[inline]
pub(crate) fn count_ray() {
    RAYS.with(|c| c.set(c.get() + 1));
}

/// Counts `n` rays traced for this thread's scope elsewhere (by work it ran in parallel
/// and counted in scopes of its own).
pub(crate) fn add_rays(n: u64) {
    RAYS.with(|c| c.set(c.get() + n));
}

/// Runs `work` and returns its result with the number of rays it traced on this thread.
/// The count of an enclosing scope does not include them.
pub fn count_rays<T>(work: impl FnOnce() -> T) -> (T, u64) {
    let outer = RAYS.with(|c| c.replace(0));
    // Restores the enclosing scope's count even if `work` unwinds.
    struct Restore(u64);
    impl Drop for Restore {
        fn drop(&mut self) {
            RAYS.with(|c| c.set(self.0));
        }
    }
    let restore = Restore(outer);
    let result = work();
    let rays = RAYS.with(|c| c.get());
    drop(restore);
    (result, rays)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scopes_count_their_own_rays_only() {
        let ((), outer) = count_rays(|| {
            count_ray();
            let ((), inner) = count_rays(|| {
                count_ray();
                count_ray();
            });
            assert_eq!(inner, 2);
            count_ray();
        });
        assert_eq!(outer, 2);
        let ((), none) = count_rays(|| ());
        assert_eq!(none, 0);
    }

    #[test]
    fn threads_count_separately() {
        let ((), here) = count_rays(|| {
            count_ray();
            std::thread::spawn(|| {
                let ((), there) = count_rays(|| (0..5).for_each(|_| count_ray()));
                assert_eq!(there, 5);
            })
            .join()
            .unwrap();
        });
        assert_eq!(here, 1);
    }
}
