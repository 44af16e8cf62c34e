//! Deterministic parallel loops over the model's node blocks.
//!
//! The blocks come from the model ([`crate::model::LinkSchedule::node_ranges`]),
//! never from the thread count: a reduction adds its per-block partial results in
//! block order, so it gives the same bits on any number of threads. A model with
//! one block runs serially, in index order.

use crate::model::Model;
use rayon::prelude::*;
use std::ops::Range;

/// Node count from which element-wise node loops run in parallel (about the node
/// count of a net with [`crate::forces::PARALLEL_MIN`] links).
pub const PARALLEL_NODES: usize = 16384;

/// Folds `f` over the model's node blocks and combines the partial results with
/// `join`, in block order.
pub fn reduce_node_blocks<T: Send>(
    model: &Model,
    f: impl Fn(Range<usize>) -> T + Sync + Send,
    join: impl Fn(T, T) -> T,
) -> T {
    let ranges = &model.schedule.node_ranges;
    if ranges.len() <= 1 {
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
    if ranges.len() <= 1 {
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

/// Copies `from` into `to` (same length), in parallel chunks for long slices.
pub fn copy<T: Copy + Send + Sync>(to: &mut [T], from: &[T]) {
    const CHUNK: usize = 4096;
    if to.len() >= PARALLEL_NODES {
        to.par_chunks_mut(CHUNK).zip(from.par_chunks(CHUNK)).for_each(|(t, f)| t.copy_from_slice(f));
    } else {
        to.copy_from_slice(from);
    }
}

/// Runs `f`, a serial part of a step between two parallel passes, on this thread.
/// When the model runs in parallel (several node blocks), another worker of the
/// pool, if one is idle, spins until `f` is done, so that it is awake for the
/// pass that follows; if none takes the spinning half, this thread finds it done.
///
/// An idle rayon worker goes to sleep after a few microseconds, and on this
/// project's virtual machines waking it took about as long as a pass of the
/// 100 x 100 net: around the serial part of the force pass, the last kick of that
/// net on two threads went from 19-29 us to 11-13 us (docs/performance.md).
pub fn serial_between_passes<R: Send>(model: &Model, f: impl FnOnce() -> R + Send) -> R {
    if model.schedule.node_ranges.len() <= 1 {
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
