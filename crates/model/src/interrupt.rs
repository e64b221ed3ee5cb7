//! Stopping a run part-way: a caller that may be interrupted (the Python package, whose Ctrl-C
//! must stop a minute-long sweep within moments, not at the end of a chunk of 65 536 records)
//! runs its work inside [`scoped`] with a flag of its own; the backends poll [`requested`]
//! between batches of instances (the CPU) and between dispatches (the GPU), and give up the
//! ensemble when it is set. The `fre` command needs none of this: its Ctrl-C ends the process.
//!
//! The flag belongs to the thread that calls [`scoped`], not to the process: two Python
//! threads each running fre stop independently, as Python's own Ctrl-C reaches only the main
//! thread. A backend reads the flag on the calling thread ([`current`]) and hands it to its
//! worker threads (rayon's), which do not inherit it.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How many points a loop that checks them (a point list's rows, a grid's points) checks
/// between two looks at the flag: a few milliseconds of work.
const CHECKS_PER_POLL: usize = 4096;

/// A flag that, once set, asks the work of one [`scoped`] call to stop.
pub type Flag = Arc<AtomicBool>;

thread_local! {
    static CURRENT: RefCell<Option<Flag>> = const { RefCell::new(None) };
}

/// Runs `work` on this thread with `flag` as the interrupt every backend polls (the previous
/// flag, if any, is restored after).
pub fn scoped<T>(flag: Flag, work: impl FnOnce() -> T) -> T {
    let previous = CURRENT.with(|c| c.replace(Some(flag)));
    struct Restore(Option<Flag>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            CURRENT.with(|c| *c.borrow_mut() = previous);
        }
    }
    let _restore = Restore(previous);
    work()
}

/// This thread's interrupt flag, to hand to worker threads; `None` outside [`scoped`].
pub fn current() -> Option<Flag> {
    CURRENT.with(|c| c.borrow().clone())
}

/// Whether `flag` (from [`current`]) asks the work to stop.
pub fn is_set(flag: &Option<Flag>) -> bool {
    flag.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// Whether this thread's work was asked to stop.
pub fn requested() -> bool {
    is_set(&current())
}

/// [`requested`], looked at only every [`CHECKS_PER_POLL`]-th of a loop's `i` (0 included):
/// for loops over millions of cheap checks.
pub fn requested_at(i: usize) -> bool {
    i.is_multiple_of(CHECKS_PER_POLL) && requested()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flag_is_seen_inside_its_scope_only_and_on_its_own_thread() {
        assert!(!requested(), "no flag outside a scope");
        let flag: Flag = Arc::new(AtomicBool::new(false));
        scoped(flag.clone(), || {
            assert!(!requested());
            flag.store(true, Ordering::Relaxed);
            assert!(requested());
            // Another thread has no flag of its own until it is handed one.
            assert!(!std::thread::spawn(requested).join().unwrap());
            let handed = current();
            assert!(std::thread::spawn(move || is_set(&handed)).join().unwrap());
            // A nested scope shadows, then restores.
            scoped(Arc::new(AtomicBool::new(false)), || assert!(!requested()));
            assert!(requested());
        });
        assert!(!requested(), "the flag ends with its scope");
    }
}
