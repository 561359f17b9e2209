//! Admission to a model: `workers` requests running at a time, `queue` more waiting, and past
//! that a refusal at once (429), so a burst of requests cannot pile up behind the model.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use std::time::Instant;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

pub struct Gate {
    workers: Arc<Semaphore>,
    /// Requests admitted and not yet finished, running or waiting.
    admitted: Arc<AtomicUsize>,
    capacity: usize,
}

/// A place among the admitted; dropping it (the request answered or abandoned) frees it.
pub struct Ticket {
    admitted: Arc<AtomicUsize>,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        self.admitted.fetch_sub(1, Ordering::AcqRel);
    }
}

/// A worker's turn to generate, with the ticket that got it there.
pub struct Turn {
    _permit: OwnedSemaphorePermit,
    _ticket: Ticket,
}

/// Every worker is busy and the queue is full.
#[derive(Debug)]
pub struct Full;

impl Gate {
    pub fn new(workers: usize, queue: usize) -> Self {
        let workers = workers.max(1);
        Self { workers: Arc::new(Semaphore::new(workers)), admitted: Arc::new(AtomicUsize::new(0)), capacity: workers + queue }
    }

    /// A ticket if there is room, running or queued.
    pub fn admit(&self) -> Result<Ticket, Full> {
        self.admitted
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |admitted| (admitted < self.capacity).then_some(admitted + 1))
            .map(|_| Ticket { admitted: self.admitted.clone() })
            .map_err(|_| Full)
    }

    /// Waits for a worker until `deadline`.
    pub async fn turn_by(&self, ticket: Ticket, deadline: Instant) -> Result<Turn, NoWorker> {
        match tokio::time::timeout_at(deadline.into(), self.workers.clone().acquire_owned()).await {
            Ok(Ok(permit)) => Ok(Turn { _permit: permit, _ticket: ticket }),
            Ok(Err(_)) => Err(NoWorker::Closed),
            Err(_) => Err(NoWorker::Waited),
        }
    }
}

/// Why no worker's turn came.
#[derive(Debug, PartialEq, Eq)]
pub enum NoWorker {
    /// None came free by the deadline.
    Waited,
    /// The gate was closed (it never is).
    Closed,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn past_the_workers_and_the_queue_requests_are_refused_until_one_finishes() {
        let gate = Gate::new(1, 2);
        let soon = || Instant::now() + std::time::Duration::from_secs(1);
        let running = gate.turn_by(gate.admit().unwrap(), soon()).await.unwrap();
        let waiting = [gate.admit().unwrap(), gate.admit().unwrap()];
        assert!(gate.admit().is_err(), "one running and two queued fill it");
        drop(running);
        let next = gate.admit().unwrap();
        drop(waiting);
        let _turn = gate.turn_by(next, soon()).await.expect("a free worker takes the next");
    }
}
