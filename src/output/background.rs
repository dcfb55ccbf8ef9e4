//! An [`OutputSink`] that writes on a thread of its own: the simulation copies each point
//! into a batch and goes on with the next step, and the thread encodes the batches and
//! makes the write calls. A batch is handed over when it holds [`BATCH_VALUES`] values or
//! [`BATCH_INTERVAL`] has passed since the last one (a slow run still reaches the disk
//! soon), so the thread is woken once per batch, not once per point (each wake-up is a
//! system call on both sides).
//!
//! The wrapped sink sees exactly the calls it would see directly, in the same order, so the
//! file is the same. The first `begin` (the header) runs on the caller's thread, which then
//! starts the writing thread: a header error is reported at once, and the simulation does
//! not sleep waiting for a thread that was just started (on a busy machine, being woken
//! again takes milliseconds). A later `begin` and `finish` wait for the thread (`finish`
//! returns only when the file is complete). A write error during the run is
//! reported by the first `push` after it, as a direct sink would report it from its own
//! push a few points earlier; every later point is dropped and `finish` returns the error.
//! At most [`QUEUE_BATCHES`] batches wait, so memory stays bounded when the disk is slower
//! than the simulation.
//!
//! What it buys is the encoding and the kernel's copy into the page cache, off the
//! simulation's thread: a few per cent of the arterial run's wall time (462 vectors, 2,246
//! points written), 8 % of that of a 3,000-section ladder run writing all its 74 MB.

use super::{OutputSink, Variable};
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Batches queued for the writing thread at most; `push` waits when the queue is full.
pub const QUEUE_BATCHES: usize = 8;

/// A batch is handed over once it holds this many values (64 KiB)…
pub const BATCH_VALUES: usize = 8192;
/// …or once this long has passed since the last hand-over.
pub const BATCH_INTERVAL: Duration = Duration::from_millis(100);

enum Message {
    Begin {
        title: String,
        plotname: String,
        vars: Vec<Variable>,
        complex: bool,
    },
    /// Points of `width` values each, back to back.
    Points {
        width: usize,
        values: Vec<f64>,
    },
    Finish,
}

/// The first error of the wrapped sink, raised for the simulation side to see.
#[derive(Default)]
struct Failure {
    raised: AtomicBool,
    error: Mutex<Option<io::Error>>,
}

impl Failure {
    fn record(&self, e: io::Error) {
        if let Ok(mut slot) = self.error.lock() {
            slot.get_or_insert(e);
        }
        self.raised.store(true, Ordering::Release);
    }

    /// The recorded error (a copy of its kind and message: it is reported again by
    /// `finish`).
    fn get(&self) -> Option<io::Error> {
        if !self.raised.load(Ordering::Acquire) {
            return None;
        }
        let slot = self.error.lock().ok()?;
        slot.as_ref()
            .map(|e| io::Error::new(e.kind(), e.to_string()))
    }
}

/// The writing thread's ends of the channels, and the sink, until the thread starts.
struct Unstarted {
    inner: Box<dyn OutputSink + Send>,
    inbox: Receiver<Message>,
    reply: Sender<io::Result<()>>,
    recycle: Sender<Vec<f64>>,
}

/// Writes through another sink on its own thread (see the module docs).
pub struct BackgroundSink {
    /// Until the writing thread starts (at the first call).
    unstarted: Option<Unstarted>,
    to_writer: Option<SyncSender<Message>>,
    /// Outcome of each `begin` and `finish`, in order.
    replies: Receiver<io::Result<()>>,
    /// Batch buffers the thread is done with.
    recycled: Receiver<Vec<f64>>,
    /// Points not yet handed over, and when the last batch was.
    batch: Vec<f64>,
    width: usize,
    last_handover: Instant,
    failure: Arc<Failure>,
    writer: Option<JoinHandle<()>>,
}

impl BackgroundSink {
    /// Write through `inner`; the thread starts at the first call.
    pub fn new(inner: Box<dyn OutputSink + Send>) -> Self {
        let (to_writer, inbox) = mpsc::sync_channel(QUEUE_BATCHES);
        let (reply, replies) = mpsc::channel();
        let (recycle, recycled) = mpsc::channel();
        BackgroundSink {
            unstarted: Some(Unstarted {
                inner,
                inbox,
                reply,
                recycle,
            }),
            to_writer: Some(to_writer),
            replies,
            recycled,
            batch: Vec::new(),
            width: 0,
            last_handover: Instant::now(),
            failure: Arc::new(Failure::default()),
            writer: None,
        }
    }

    /// Start the writing thread (once), after `first` has run on the wrapped sink here.
    fn start(
        &mut self,
        first: impl FnOnce(&mut dyn OutputSink) -> io::Result<()>,
    ) -> io::Result<()> {
        let Some(mut unstarted) = self.unstarted.take() else {
            return Ok(());
        };
        first(unstarted.inner.as_mut())?;
        let shared = self.failure.clone();
        let writer = std::thread::Builder::new()
            .name("output".into())
            .spawn(move || {
                let u = unstarted;
                serve(u.inner, &u.inbox, &u.reply, &u.recycle, &shared)
            })?;
        self.writer = Some(writer);
        Ok(())
    }

    fn send(&self, message: Message) -> io::Result<()> {
        let gone = || io::Error::other("the output thread stopped");
        let to_writer = self.to_writer.as_ref().ok_or_else(gone)?;
        to_writer.send(message).map_err(|_| gone())
    }

    /// Hand the batch over (when it holds any point), taking a recycled buffer for the next.
    fn hand_over(&mut self) -> io::Result<()> {
        self.last_handover = Instant::now();
        if self.batch.is_empty() {
            return Ok(());
        }
        let mut next = self.recycled.try_recv().unwrap_or_default();
        next.clear();
        let values = std::mem::replace(&mut self.batch, next);
        self.send(Message::Points {
            width: self.width,
            values,
        })
    }

    /// Hand over the pending points, send `message` and wait for the thread's answer to it.
    fn call(&mut self, message: Message) -> io::Result<()> {
        self.hand_over()?;
        self.send(message)?;
        self.replies
            .recv()
            .unwrap_or_else(|_| Err(io::Error::other("the output thread stopped")))
    }
}

/// The writing thread: apply every message to `inner` in order; after the first error,
/// drop the points and answer `finish` with that error.
fn serve(
    mut inner: Box<dyn OutputSink + Send>,
    inbox: &Receiver<Message>,
    reply: &Sender<io::Result<()>>,
    recycle: &Sender<Vec<f64>>,
    failure: &Failure,
) {
    let mut failed = false;
    for message in inbox {
        match message {
            Message::Begin {
                title,
                plotname,
                vars,
                complex,
            } => {
                let outcome = match complex {
                    true => inner.begin_complex(&title, &plotname, &vars),
                    false => inner.begin(&title, &plotname, &vars),
                };
                let _ = reply.send(outcome);
            }
            Message::Points { width, values } => {
                // An empty point comes alone (see `push`).
                let count = values.len().checked_div(width).unwrap_or(1);
                for k in 0..count {
                    if failed {
                        break;
                    }
                    let point = &values[k * width..(k + 1) * width];
                    if let Err(e) = inner.push(point) {
                        failed = true;
                        failure.record(e);
                    }
                }
                let _ = recycle.send(values);
            }
            Message::Finish => {
                let outcome = match failure.get() {
                    Some(e) => {
                        // Still complete the file with the points written before the error.
                        let _ = inner.finish();
                        Err(e)
                    }
                    None => inner.finish(),
                };
                let _ = reply.send(outcome);
            }
        }
    }
}

impl BackgroundSink {
    fn begin_plot(
        &mut self,
        title: &str,
        plotname: &str,
        vars: &[Variable],
        complex: bool,
    ) -> io::Result<()> {
        let width = vars.len() * if complex { 2 } else { 1 };
        if self.unstarted.is_some() {
            self.width = width;
            return self.start(|inner| match complex {
                true => inner.begin_complex(title, plotname, vars),
                false => inner.begin(title, plotname, vars),
            });
        }
        self.hand_over()?;
        self.width = width;
        self.call(Message::Begin {
            title: title.to_string(),
            plotname: plotname.to_string(),
            vars: vars.to_vec(),
            complex,
        })
    }
}

impl OutputSink for BackgroundSink {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.begin_plot(title, plotname, vars, false)
    }

    fn begin_complex(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.begin_plot(title, plotname, vars, true)
    }

    fn push(&mut self, values: &[f64]) -> io::Result<()> {
        self.start(|_| Ok(()))?;
        if let Some(e) = self.failure.get() {
            return Err(e);
        }
        // A point of another width than `begin` announced, or an empty one, goes alone, as
        // it came.
        if values.len() != self.width || values.is_empty() {
            self.hand_over()?;
            self.batch.extend_from_slice(values);
            let width = values.len();
            let values = std::mem::take(&mut self.batch);
            return self.send(Message::Points { width, values });
        }
        self.batch.extend_from_slice(values);
        if self.batch.len() >= BATCH_VALUES || self.last_handover.elapsed() >= BATCH_INTERVAL {
            self.hand_over()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.start(|_| Ok(()))?;
        self.call(Message::Finish)
    }
}

impl Drop for BackgroundSink {
    /// Hand over what is pending, close the queue and wait for the thread, so whatever it
    /// holds is written out.
    fn drop(&mut self) {
        let _ = self.hand_over();
        self.to_writer = None;
        if let Some(writer) = self.writer.take() {
            let _ = writer.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::{VarKind, Waveforms};
    use std::sync::mpsc::Sender as Tx;

    /// Records what it receives into a channel (so the test can read it after the thread
    /// took the sink), with the thread it ran on, failing the push of point `fail_at` when
    /// given (push 0: the header).
    struct Probe {
        seen: Tx<String>,
        pushes: usize,
        fail_at: Option<usize>,
    }

    impl OutputSink for Probe {
        fn begin(&mut self, title: &str, _: &str, vars: &[Variable]) -> io::Result<()> {
            if self.fail_at == Some(0) {
                return Err(io::Error::other("no space for the header"));
            }
            let thread = std::thread::current();
            let on = thread.name().unwrap_or("?");
            let _ = self
                .seen
                .send(format!("begin {title} {} on {on}", vars.len()));
            Ok(())
        }
        fn push(&mut self, values: &[f64]) -> io::Result<()> {
            self.pushes += 1;
            if Some(self.pushes) == self.fail_at {
                return Err(io::Error::other("disk full"));
            }
            let _ = self.seen.send(format!("push {values:?}"));
            Ok(())
        }
        fn finish(&mut self) -> io::Result<()> {
            let _ = self.seen.send("finish".into());
            Ok(())
        }
    }

    fn vars() -> Vec<Variable> {
        ["time", "v(a)"]
            .map(|name| Variable {
                name: name.into(),
                kind: VarKind::Voltage,
            })
            .to_vec()
    }

    /// A background sink over a [`Probe`] (failing at push `fail_at`), its plot begun, and
    /// the log of what the probe received.
    fn started(fail_at: Option<usize>) -> (BackgroundSink, mpsc::Receiver<String>) {
        let (seen, log) = mpsc::channel();
        let probe = Probe {
            seen,
            pushes: 0,
            fail_at,
        };
        let mut sink = BackgroundSink::new(Box::new(probe));
        sink.begin("t", "Transient Analysis", &vars()).unwrap();
        (sink, log)
    }

    #[test]
    fn the_header_is_written_by_the_caller_and_its_error_reported_at_once() {
        let (seen, log) = mpsc::channel();
        let failing = Probe {
            seen,
            pushes: 0,
            fail_at: Some(0),
        };
        let mut sink = BackgroundSink::new(Box::new(failing));
        let begun = sink.begin("t", "Transient Analysis", &vars());
        assert_eq!(
            begun.map_err(|e| e.to_string()),
            Err("no space for the header".into())
        );
        assert!(
            sink.writer.is_none(),
            "no thread for a sink that failed its header"
        );
        drop(sink);
        assert_eq!(log.try_iter().count(), 0);

        let (sink, log) = started(None);
        let caller = std::thread::current().name().unwrap_or("?").to_string();
        assert_eq!(log.try_recv().unwrap(), format!("begin t 2 on {caller}"));
        assert!(
            sink.writer.is_some(),
            "the thread runs once the header is written"
        );
    }

    #[test]
    fn a_second_plot_goes_through_the_thread() {
        let (mut sink, log) = started(None);
        sink.push(&[0.0, 1.0]).unwrap();
        sink.begin("u", "Transient Analysis", &vars()).unwrap();
        sink.finish().unwrap();
        drop(sink);
        let calls: Vec<String> = log.try_iter().collect();
        assert_eq!(
            calls[1..],
            ["push [0.0, 1.0]", "begin u 2 on output", "finish"]
        );
    }

    #[test]
    fn forwards_every_call_in_order() {
        let (mut sink, log) = started(None);
        let mut direct = Waveforms::default();
        direct.begin("t", "Transient Analysis", &vars()).unwrap();
        for k in 0..500 {
            let point = [k as f64 * 1e-3, (k as f64).sin()];
            sink.push(&point).unwrap();
            direct.push(&point).unwrap();
        }
        sink.finish().unwrap();
        drop(sink);
        let calls: Vec<String> = log.try_iter().collect();
        assert_eq!(calls.len(), 502);
        assert!(calls[0].starts_with("begin t 2 on "));
        for (k, call) in calls[1..501].iter().enumerate() {
            let expect = [direct.data[0][k], direct.data[1][k]];
            assert_eq!(call, &format!("push {expect:?}"));
        }
        assert_eq!(calls[501], "finish");
    }

    #[test]
    fn a_write_error_reaches_finish_and_push_and_the_file_is_finished() {
        let (mut sink, log) = started(Some(3));
        for k in 0..10 {
            // The thread runs behind: the failure may or may not have surfaced yet.
            let _ = sink.push(&[k as f64, 0.0]);
        }
        let finished = sink.finish();
        assert_eq!(finished.map_err(|e| e.to_string()), Err("disk full".into()));
        // Once the thread has seen the failure, every push reports it at once.
        let pushed = sink.push(&[11.0, 0.0]);
        assert_eq!(pushed.map_err(|e| e.to_string()), Err("disk full".into()));
        drop(sink);
        let calls: Vec<String> = log.try_iter().collect();
        // Two points written before the failure, none after it; the file still finished.
        assert_eq!(calls.iter().filter(|c| c.starts_with("push")).count(), 2);
        assert_eq!(calls.last().map(String::as_str), Some("finish"));
    }

    #[test]
    fn a_slow_run_hands_points_over_within_the_interval() {
        let (mut sink, log) = started(None);
        sink.push(&[0.0, 1.0]).unwrap();
        std::thread::sleep(BATCH_INTERVAL + Duration::from_millis(20));
        // This push finds the interval passed and hands both points over.
        sink.push(&[1.0, 2.0]).unwrap();
        let mut written = Vec::new();
        while written.len() < 3 {
            written.push(log.recv_timeout(Duration::from_secs(10)).unwrap());
        }
        assert_eq!(written[1..], ["push [0.0, 1.0]", "push [1.0, 2.0]"]);
        sink.finish().unwrap();
    }
}
