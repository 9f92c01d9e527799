//! The CPU's cycle counter, read in one place: the engine's stage instrumentation counts
//! cycles with it and the machine report measures its rate.

/// Reads the CPU time-stamp counter (x86_64 `rdtsc`); `None` on other targets.
pub fn cycle_counter() -> Option<u64> {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `_rdtsc` has no preconditions; every x86_64 CPU has the instruction and
        // it only reads the counter.
        Some(unsafe { std::arch::x86_64::_rdtsc() })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_counter_advances_where_there_is_one() {
        if let (Some(a), Some(b)) = (super::cycle_counter(), {
            std::thread::sleep(std::time::Duration::from_millis(2));
            super::cycle_counter()
        }) {
            assert!(b > a, "{a} then {b}");
        }
    }
}
