//! Deterministic parallel loops over the model's node blocks.
//!
//! The blocks come from the model ([`crate::model::LinkSchedule::node_ranges`]),
//! never from the thread count: a reduction adds its per-block partial results in
//! block order, so it gives the same bits on any number of threads. A model with
//! one block runs serially, in index order.

use crate::model::Model;
use rayon::prelude::*;
use std::ops::Range;

/// Folds `f` over the model's node blocks and combines the partial results with
/// `join`, in block order.
pub fn reduce_node_blocks<T: Send>(
    model: &Model,
    f: impl Fn(Range<usize>) -> T + Sync + Send,
    join: impl Fn(T, T) -> T,
) -> T {
    let ranges = &model.schedule.node_ranges;
    if !model.schedule.is_parallel() {
        return f(0..model.node_count);
    }
    let parts: Vec<T> = ranges.par_iter().map(|&(a, b)| f(a as usize..b as usize)).collect();
    parts.into_iter().reduce(join).expect("a model has at least one block")
}

/// As [`reduce_node_blocks`], with each block also given its part of `data` (one
/// entry per node) to change: the blocks run in parallel over disjoint parts.
pub fn reduce_node_blocks_mut<T: Send, X: Send>(
    model: &Model,
    data: &mut [X],
    f: impl Fn(Range<usize>, &mut [X]) -> T + Sync + Send,
    join: impl Fn(T, T) -> T,
) -> T {
    let ranges = &model.schedule.node_ranges;
    if !model.schedule.is_parallel() {
        return f(0..model.node_count, data);
    }
    let mut parts = Vec::with_capacity(ranges.len());
    let mut rest = data;
    for &(a, b) in ranges {
        let (part, tail) = std::mem::take(&mut rest).split_at_mut((b - a) as usize);
        rest = tail;
        parts.push((a as usize..b as usize, part));
    }
    let parts: Vec<T> = parts.into_par_iter().map(|(r, part)| f(r, part)).collect();
    parts.into_iter().reduce(join).expect("a model has at least one block")
}

/// Runs `f`, a serial part of a step between two parallel passes, on this thread.
/// When the model runs in parallel (`parallel`: it has several node blocks),
/// another worker of the pool, if one is idle, spins until `f` is done, so that
/// it is awake for the pass that follows; if none takes the spinning half, this
/// thread finds it done.
///
/// An idle rayon worker goes to sleep after a few microseconds, and on this
/// project's virtual machines waking it took about as long as a pass of the
/// 100 x 100 net: around the serial part of the force pass, the last kick of that
/// net on two threads went from 19-29 us to 11-13 us (docs/performance.md).
pub fn keep_awake<R: Send>(parallel: bool, f: impl FnOnce() -> R + Send) -> R {
    if !parallel {
        return f();
    }
    let done = std::sync::atomic::AtomicBool::new(false);
    let (r, ()) = rayon::join(
        || {
            let r = f();
            done.store(true, std::sync::atomic::Ordering::Release);
            r
        },
        || {
            while !done.load(std::sync::atomic::Ordering::Acquire) {
                std::hint::spin_loop();
            }
        },
    );
    r
}
