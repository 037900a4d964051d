//! `stream --realtime`: replaying a recorded input at its own frame times.

use std::time::{Duration, Instant};

/// `--realtime`: holds each frame until its time since the first frame has passed on the wall
/// clock. A frame earlier than the one before (the recording restarted, or a second one
/// follows) starts the clock anew from it; frames of several bodies at one time pass together.
pub struct Pacer {
    /// The wall-clock instant and frame time the clock started from, and the last frame time.
    origin: Option<(Instant, f64)>,
    last: f64,
}

impl Pacer {
    pub fn new() -> Pacer {
        Pacer {
            origin: None,
            last: f64::NEG_INFINITY,
        }
    }

    /// Sleeps until frame time `t` is due.
    pub fn wait(&mut self, t: f64) {
        let restart = t < self.last;
        self.last = t;
        let (start, t0) = match self.origin {
            Some(o) if !restart => o,
            _ => {
                self.origin = Some((Instant::now(), t));
                return;
            }
        };
        if let Some(left) = Duration::try_from_secs_f64(t - t0)
            .ok()
            .and_then(|d| (start + d).checked_duration_since(Instant::now()))
        {
            std::thread::sleep(left);
        }
    }
}
