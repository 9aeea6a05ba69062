//! Every parallelism decision of the library lives here.
//!
//! Work is parallel across independent items only (the axes of a recording,
//! and within one axis the decomposition of the record and the two halves of
//! its cross-validation), each item is computed by the same sequential code, so
//! results are bit-identical whatever the number of threads. Set `IEMD_PARALLELISM=false`
//! (or `0`, `off`) to run everything on the calling thread; the number of
//! threads otherwise follows rayon (`RAYON_NUM_THREADS`, or a pool the caller
//! installs, as the CLI's `--threads` does).
//!
//! Without the `parallel` feature (on by default) there is no rayon: every
//! function here runs its items one after the other on the calling thread,
//! with the same results, bit for bit.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

const ENV_SWITCH: &str = "IEMD_PARALLELISM";

/// Whether parallel execution is enabled: on unless `IEMD_PARALLELISM` says
/// off, and always off when the crate is built without the `parallel` feature.
pub fn enabled() -> bool {
    if !cfg!(feature = "parallel") {
        return false;
    }
    match std::env::var(ENV_SWITCH) {
        Ok(v) => !matches!(
            v.trim().to_ascii_lowercase().as_str(),
            "0" | "false" | "off" | "no"
        ),
        Err(_) => true,
    }
}

/// `items.iter().map(f).collect()`, across threads when parallelism is enabled.
/// The output order is the input order.
pub fn map<T, R, F>(items: &[T], f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync + Send,
{
    #[cfg(feature = "parallel")]
    if enabled() && items.len() > 1 {
        return items.par_iter().map(f).collect();
    }
    items.iter().map(f).collect()
}

/// [`map`] when `parallel` holds, else on the calling thread (what a caller
/// whose items are too large to hold side by side asks for).
pub fn map_if<T, R, F>(parallel: bool, items: &[T], f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync + Send,
{
    if parallel {
        map(items, f)
    } else {
        items.iter().map(f).collect()
    }
}

/// [`join`] when `parallel` holds, else `(a(), b())`.
pub fn join_if<A, B, RA, RB>(parallel: bool, a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if parallel { join(a, b) } else { (a(), b()) }
}

/// `(a(), b())`, the two on different threads when parallelism is enabled and a
/// thread is free (rayon's work stealing); the result does not depend on which.
pub fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    #[cfg(feature = "parallel")]
    if enabled() {
        return rayon::join(a, b);
    }
    (a(), b())
}

/// [`map_if`] that also reports progress: `progress(done, total)` is called
/// once as each item finishes (from the thread that computed it, so `done`
/// counts completions in whatever order they happen), with `total =
/// items.len()`. The results are those of [`map`], in input order.
pub fn map_with_progress<T, R, F>(
    parallel: bool,
    items: &[T],
    f: F,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync + Send,
{
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let total = items.len();
    map_if(parallel, items, |x| {
        let r = f(x);
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
        r
    })
}

/// `f()` in a rayon pool of `threads` threads; built without the `parallel`
/// feature there is no pool and `f` runs on the calling thread.
#[cfg(test)]
pub(crate) fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    #[cfg(feature = "parallel")]
    return rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f);
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        f()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn progress_counts_every_item_once_and_keeps_the_order() {
        let items: Vec<u64> = (0..7).collect();
        let seen = Mutex::new(Vec::new());
        let out = map_with_progress(true, &items, |x| x * x, &|done, total| {
            seen.lock().unwrap().push((done, total));
        });
        assert_eq!(out, items.iter().map(|x| x * x).collect::<Vec<_>>());
        let mut seen = seen.into_inner().unwrap();
        seen.sort();
        assert_eq!(seen, (1..=7).map(|d| (d, 7)).collect::<Vec<_>>());
    }
}
