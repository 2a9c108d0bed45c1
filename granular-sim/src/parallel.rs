//! Parallel loops whose scheduling is compiled once per item type, not once per caller: the
//! work on an item is a `dyn` call. A caller generic over the contact law (a binary offers 24
//! laws) would otherwise instantiate rayon's machinery for each law and each closure. Meant for
//! loops over few, large items (the force loop's parts, replicas, chunks of grains), beside
//! which one indirect call an item costs nothing.

use rayon::prelude::*;

/// `work(item)` for every item, in parallel on the current pool, or in order on the calling
/// thread where `serial` (work too small to hand to another thread).
pub fn for_each_mut<W: Send>(items: &mut [W], serial: bool, work: &(dyn Fn(&mut W) + Sync)) {
    if serial {
        items.iter_mut().for_each(work);
    } else {
        items.par_iter_mut().for_each(work);
    }
}

/// `work(k)` for every `k < n`, in parallel on the current pool, the results in the order of `k`.
pub fn map_indices<R: Send>(n: usize, work: &(dyn Fn(usize) -> R + Sync)) -> Vec<R> {
    (0..n).into_par_iter().map(work).collect()
}
