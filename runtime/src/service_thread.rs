//! The decision service on a thread of its own, inside a
//! [`std::thread::scope`]: what the demo, `serve`, `latency` and the
//! services' tests share. The thread places itself (CPU, SCHED_FIFO) if
//! asked, opens its node and serves until it is stopped; the caller waits
//! until its ports are open, publishes, and stops it for its counts.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::{Scope, ScopedJoinHandle};
use std::time::{Duration, Instant};

use crate::decision::{serve, Bridge, ServiceStats};
use crate::live::telemetry::Telemetry;
use crate::placement::{fifo_priority, pin_current_thread};
use crate::services::{node, Names, TransportError};

/// Where the service's thread runs. Placement is an optimisation: when it
/// is refused, a `strict` service fails, any other logs a warning and runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct Placement {
    /// Pin the thread to this CPU.
    pub cpu: Option<usize>,
    /// Run it under SCHED_FIFO at this priority (1–99; needs the privilege).
    pub fifo_priority: Option<i32>,
    /// Fail when the placement is refused (a latency measurement does).
    pub strict: bool,
}

/// Why the service's thread failed.
#[derive(Debug, thiserror::Error)]
pub enum ServiceThreadError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A strict placement was refused.
    #[error("cannot {what}: {cause}")]
    Placement {
        /// What was asked.
        what: String,
        /// The system's answer.
        cause: std::io::Error,
    },
    /// Its ports were not open within this time.
    #[error("the decision service did not start within {0:?}")]
    NotStarted(Duration),
    /// The thread panicked.
    #[error("the decision service panicked")]
    Panicked,
    /// The thread could not be started.
    #[error("cannot start the decision service's thread: {0}")]
    Spawn(std::io::Error),
}

/// The service's two flags: set by it once its ports are open (`ready`),
/// set by the caller to end it (`stop`; the service sets it too when it
/// ends by itself, on an error). They outlive the scope.
#[derive(Debug, Default)]
pub struct ServiceFlags {
    ready: AtomicBool,
    stop: AtomicBool,
}

impl ServiceFlags {
    /// The flag that ends the service, for a caller that stops it from
    /// elsewhere (a signal, a duration).
    pub fn stop_flag(&self) -> &AtomicBool {
        &self.stop
    }
}

/// A running service.
pub struct ServiceRun<'scope> {
    handle: ScopedJoinHandle<'scope, Result<ServiceStats, ServiceThreadError>>,
    flags: &'scope ServiceFlags,
}

/// What a service serves, and as whom.
pub struct ServiceSetup<'a> {
    /// The iceoryx2 node's name.
    pub node: String,
    /// The service names (production or a run's).
    pub names: Names,
    /// The bridges, each with its engine.
    pub bridges: Vec<Bridge<'a>>,
    /// A ground stream silent this long is stale.
    pub deadline: Duration,
    /// Where its thread runs.
    pub placement: Placement,
    /// Telemetry for the operators' page and the metrics, if served.
    pub live: Option<Arc<Telemetry>>,
}

/// Stack of the service's thread. An engine is a value of 0.78 MB (its
/// state and its model), and the service moves its bridges' engines and
/// their look-ahead forks through its frames: the 2 MiB a thread gets by
/// default overflowed (a look-ahead test, seen on this machine).
pub const SERVICE_STACK: usize = 32 << 20;

/// Starts `setup` on a thread of `scope` (named `decision-service`, with
/// [`SERVICE_STACK`]).
pub fn spawn_service<'scope, 'env>(
    scope: &'scope Scope<'scope, 'env>,
    flags: &'env ServiceFlags,
    setup: ServiceSetup<'env>,
) -> Result<ServiceRun<'scope>, ServiceThreadError> {
    let thread = std::thread::Builder::new()
        .name("decision-service".into())
        .stack_size(SERVICE_STACK);
    let handle = thread
        .spawn_scoped(scope, move || {
            place(setup.placement)?;
            let n = node(&setup.node)?;
            let stats = serve(
                &n,
                &setup.names,
                setup.bridges,
                setup.deadline,
                (&flags.ready, &flags.stop),
                setup.live,
            );
            // An early failure must not leave a caller waiting for `ready`, nor
            // one waiting for the stop (a duration, a signal) after a failure.
            flags.ready.store(true, Ordering::Release);
            flags.stop.store(true, Ordering::Relaxed);
            Ok(stats?)
        })
        .map_err(ServiceThreadError::Spawn)?;
    Ok(ServiceRun { handle, flags })
}

/// Applies `p` to the current thread.
fn place(p: Placement) -> Result<(), ServiceThreadError> {
    let refused = |what: String, cause: std::io::Error| {
        if p.strict {
            Err(ServiceThreadError::Placement { what, cause })
        } else {
            log::warn!("cannot {what}: {cause}; the service runs without it");
            Ok(())
        }
    };
    if let Some(cpu) = p.cpu {
        if let Err(e) = pin_current_thread(cpu) {
            refused(format!("pin the service to CPU {cpu}"), e)?;
        }
    }
    if let Some(priority) = p.fifo_priority {
        if let Err(e) = fifo_priority(priority) {
            refused(format!("run the service under SCHED_FIFO {priority}"), e)?;
        }
    }
    Ok(())
}

impl ServiceRun<'_> {
    /// Waits until the service's ports are open (at most `timeout`); a
    /// service that failed to start returns its error here.
    pub fn wait_ready(self, timeout: Duration) -> Result<Self, ServiceThreadError> {
        let t0 = Instant::now();
        loop {
            // A failed start sets `ready` too (so that no one waits for
            // ever): a thread already ended has failed, or was stopped.
            if self.handle.is_finished() {
                return Err(match self.join() {
                    Err(e) => e,
                    Ok(_) => ServiceThreadError::NotStarted(t0.elapsed()),
                });
            }
            if self.flags.ready.load(Ordering::Acquire) {
                return Ok(self);
            }
            if t0.elapsed() > timeout {
                self.flags.stop.store(true, Ordering::Relaxed);
                return Err(ServiceThreadError::NotStarted(timeout));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Stops the service and returns what it counted.
    pub fn stop(self) -> Result<ServiceStats, ServiceThreadError> {
        self.flags.stop.store(true, Ordering::Relaxed);
        self.join()
    }

    /// Waits for the service to end (someone else sets its stop flag).
    pub fn join(self) -> Result<ServiceStats, ServiceThreadError> {
        self.handle
            .join()
            .map_err(|_| ServiceThreadError::Panicked)?
    }
}
