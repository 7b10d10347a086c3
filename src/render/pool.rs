//! Scratch state handed from one parallel task to the next: image rows are
//! one task each (so that threads share out uneven rows evenly), and a fresh
//! context per row would grow its buffers anew every time.

use std::sync::Mutex;

/// A pool of reusable values (per-thread scratch such as a
/// [`crate::accel::TraceContext`]): a task takes one, or makes one when the
/// pool is empty, and gives it back when done. What a task computes must not
/// depend on which value it got (reset what carries over, such as counters
/// and seeds).
///
/// ```
/// use patchtrace::render::Pool;
/// let pool: Pool<Vec<u8>> = Pool::new();
/// let mut buf = pool.take_or(Vec::new);
/// buf.clear();
/// buf.extend_from_slice(b"row");
/// pool.give(buf);
/// assert_eq!(pool.take_or(Vec::new), b"row".to_vec());
/// ```
#[derive(Debug, Default)]
pub struct Pool<T> {
    free: Mutex<Vec<T>>,
}

impl<T> Pool<T> {
    /// An empty pool.
    pub fn new() -> Self {
        Pool {
            free: Mutex::new(Vec::new()),
        }
    }

    /// A value from the pool, or `make()` when it is empty.
    pub fn take_or(&self, make: impl FnOnce() -> T) -> T {
        let taken = self.free.lock().unwrap_or_else(|e| e.into_inner()).pop();
        taken.unwrap_or_else(make)
    }

    /// Return a value for later tasks.
    pub fn give(&self, value: T) {
        self.free
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(value);
    }

    /// `f` on a value taken from the pool (or `make()` when it is empty),
    /// which goes back to the pool afterwards.
    ///
    /// ```
    /// use patchtrace::render::Pool;
    /// let pool: Pool<Vec<u8>> = Pool::new();
    /// let len = pool.with(Vec::new, |buf| {
    ///     buf.push(7);
    ///     buf.len()
    /// });
    /// assert_eq!((len, pool.take_or(Vec::new)), (1, vec![7]));
    /// ```
    pub fn with<R>(&self, make: impl FnOnce() -> T, f: impl FnOnce(&mut T) -> R) -> R {
        let mut value = self.take_or(make);
        let r = f(&mut value);
        self.give(value);
        r
    }
}
