//! The bounded render queue: `workers` renders run, at most `max_waiting`
//! wait, anyone beyond is turned away at once. Independent of HTTP; the
//! handlers map [`Rejected`] to 503 + Retry-After.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Why a render was not admitted.
#[derive(Debug, PartialEq, Eq)]
pub enum Rejected {
    /// This many renders were already waiting.
    Full { waiting: usize },
    /// The service is shutting down.
    Closed,
}

/// A bounded render queue: `workers` renders run, at most `max_waiting`
/// wait; anyone beyond is turned away at once rather than queued without
/// bound.
pub struct Queue {
    permits: Arc<Semaphore>,
    waiting: AtomicUsize,
    max_waiting: usize,
}

struct Waiting<'a>(&'a AtomicUsize, &'a prometheus::IntGauge);

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        let n = self.0.fetch_sub(1, Ordering::SeqCst) - 1;
        self.1.set(n as i64);
    }
}

impl Queue {
    pub fn new(workers: usize, max_waiting: usize) -> Queue {
        Queue {
            permits: Arc::new(Semaphore::new(workers.max(1))),
            waiting: AtomicUsize::new(0),
            max_waiting,
        }
    }

    /// A permit to render, waiting if all workers are busy; refused at once
    /// when `max_waiting` renders already wait.
    pub async fn acquire(
        &self,
        depth: &prometheus::IntGauge,
    ) -> Result<OwnedSemaphorePermit, Rejected> {
        if let Ok(p) = self.permits.clone().try_acquire_owned() {
            return Ok(p);
        }
        let before = self.waiting.fetch_add(1, Ordering::SeqCst);
        let _guard = Waiting(&self.waiting, depth);
        depth.set(before as i64 + 1);
        if before >= self.max_waiting {
            return Err(Rejected::Full { waiting: before });
        }
        self.permits
            .clone()
            .acquire_owned()
            .await
            .map_err(|_| Rejected::Closed)
    }
}
