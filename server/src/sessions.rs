//! The session registry. Each session keeps one ring buffer of its last messages, bounded in count
//! and in bytes, and every subscriber is a cursor into it: replay after a `Last-Event-ID` and live
//! delivery are the same read. So a session's memory is its ring whatever its subscribers do, and a
//! pusher never waits on a slow subscriber: one whose cursor the ring has left behind is told how
//! many messages it skipped and carries on from the oldest kept.
//!
//! One lock covers the whole registry. Every operation under it is short (at most one copy of a
//! message), and holding it for create, publish, read and the idle sweep alike leaves no moment
//! where a session is half gone.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use rand::Rng;
use rand::distr::Alphanumeric;
use tokio::sync::watch;

use super::config::ServerConfig;

/// Characters in a session id: 16 alphanumerics carry 95 random bits and need no URL escaping.
const ID_CHARS: usize = 16;

/// One relayed push, already serialised once for every subscriber.
#[derive(Debug, Clone)]
pub struct Message {
    /// Per-session sequence number, from 1; the SSE event id.
    pub seq: u64,
    pub data: Arc<str>,
}

/// What a subscriber receives next.
#[derive(Debug, Clone)]
pub enum Delivery {
    Message(Message),
    /// Messages this subscriber will never see: the ring dropped them before it read them.
    Lagged {
        skipped: u64,
    },
}

#[derive(Debug, PartialEq, Eq)]
pub struct TooManySessions {
    pub max: usize,
}

struct Session {
    next_seq: u64,
    recent: VecDeque<Message>,
    recent_bytes: usize,
    /// The newest sequence number, watched by the subscribers; its receivers are the subscribers.
    newest: watch::Sender<u64>,
    /// Last push, or last time the sweep saw a subscriber.
    last_active: Instant,
}

impl Session {
    /// What follows message `after`: a lag notice if the ring no longer reaches back to it, then
    /// every kept message after it; and the newest sequence number, which they account for.
    fn read_after(&self, after: u64) -> (VecDeque<Delivery>, u64) {
        let newest = self.next_seq - 1;
        let first_kept = self.recent.front().map_or(self.next_seq, |message| message.seq);
        let skipped = first_kept.saturating_sub(after + 1);
        let lag = (skipped > 0).then_some(Delivery::Lagged { skipped });
        // Sequence numbers in the ring are consecutive, so the first unread one has this index.
        let first_unread = usize::try_from((after + 1).saturating_sub(first_kept)).unwrap_or(usize::MAX);
        let unread = self.recent.iter().skip(first_unread).cloned().map(Delivery::Message);
        (lag.into_iter().chain(unread).collect(), newest)
    }
}

pub struct Relay {
    sessions: Mutex<HashMap<String, Session>>,
    buffer_messages: usize,
    buffer_bytes: usize,
    max_sessions: usize,
}

impl Relay {
    pub fn new(config: &ServerConfig) -> Self {
        Self {
            sessions: Mutex::new(HashMap::new()),
            // A ring that keeps nothing would report every push as skipped.
            buffer_messages: config.buffer_messages.max(1),
            buffer_bytes: config.buffer_bytes,
            max_sessions: config.max_sessions,
        }
    }

    /// Opens a session and returns its random id.
    pub fn create(&self) -> Result<String, TooManySessions> {
        let mut sessions = self.lock();
        if sessions.len() >= self.max_sessions {
            return Err(TooManySessions { max: self.max_sessions });
        }
        let id = loop {
            let candidate: String = rand::rng().sample_iter(Alphanumeric).take(ID_CHARS).map(char::from).collect();
            if !sessions.contains_key(&candidate) {
                break candidate;
            }
        };
        let session = Session {
            next_seq: 1,
            recent: VecDeque::new(),
            recent_bytes: 0,
            newest: watch::Sender::new(0),
            last_active: Instant::now(),
        };
        sessions.insert(id.clone(), session);
        Ok(id)
    }

    pub fn contains(&self, id: &str) -> bool {
        self.lock().contains_key(id)
    }

    /// Sessions open now.
    pub fn count(&self) -> usize {
        self.lock().len()
    }

    /// Gives the session's next sequence number to `render`, which makes the message's data, keeps
    /// the message in the ring and wakes the subscribers. `None` for an unknown session.
    pub fn publish(&self, id: &str, render: impl FnOnce(u64) -> String) -> Option<u64> {
        let mut sessions = self.lock();
        let session = sessions.get_mut(id)?;
        let seq = session.next_seq;
        session.next_seq += 1;
        let message = Message { seq, data: render(seq).into() };
        session.recent_bytes += message.data.len();
        session.recent.push_back(message);
        // The newest message stays even if it alone is over the byte budget.
        while session.recent.len() > self.buffer_messages
            || (session.recent_bytes > self.buffer_bytes && session.recent.len() > 1)
        {
            if let Some(oldest) = session.recent.pop_front() {
                session.recent_bytes -= oldest.data.len();
            }
        }
        session.newest.send_replace(seq);
        session.last_active = Instant::now();
        Some(seq)
    }

    /// Subscribes to a session's messages after `after` (a `Last-Event-ID`; without one, from the
    /// next message on). `None` for an unknown session.
    pub fn subscribe(self: &Arc<Self>, id: &str, after: Option<u64>) -> Option<Subscription> {
        let sessions = self.lock();
        let session = sessions.get(id)?;
        let newest = session.next_seq - 1;
        Some(Subscription {
            relay: Arc::clone(self),
            id: id.to_owned(),
            // A Last-Event-ID from beyond the newest message would hide the next ones.
            after: after.map_or(newest, |after| after.min(newest)),
            unsent: VecDeque::new(),
            newest: session.newest.subscribe(),
        })
    }

    /// Drops sessions with no subscriber that have had no push for `idle`; returns how many.
    pub fn drop_idle(&self, idle: Duration) -> usize {
        let now = Instant::now();
        let mut sessions = self.lock();
        let before = sessions.len();
        sessions.retain(|_, session| {
            let watched = session.newest.receiver_count() > 0;
            if watched {
                session.last_active = now;
            }
            watched || now.duration_since(session.last_active) < idle
        });
        before - sessions.len()
    }

    /// What follows message `after` in session `id`; `None` once the session is gone.
    fn read_after(&self, id: &str, after: u64) -> Option<(VecDeque<Delivery>, u64)> {
        Some(self.lock().get(id)?.read_after(after))
    }

    /// The registry stays usable even if a thread panicked while holding the lock: every
    /// operation leaves it consistent before doing anything that could panic.
    fn lock(&self) -> MutexGuard<'_, HashMap<String, Session>> {
        self.sessions.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// One subscriber's cursor into a session's ring.
pub struct Subscription {
    relay: Arc<Relay>,
    id: String,
    /// The newest sequence number already delivered or reported skipped.
    after: u64,
    unsent: VecDeque<Delivery>,
    newest: watch::Receiver<u64>,
}

impl Subscription {
    /// The next delivery, waiting for a push if there is none; `None` once the session is gone.
    pub async fn next(&mut self) -> Option<Delivery> {
        loop {
            if let Some(delivery) = self.unsent.pop_front() {
                return Some(delivery);
            }
            let (unsent, newest) = self.relay.read_after(&self.id, self.after)?;
            (self.unsent, self.after) = (unsent, newest);
            if self.unsent.is_empty() {
                // Returns at once if a push came since it last returned, so one that landed
                // between the read above and this wait is not missed.
                self.newest.changed().await.ok()?;
            }
        }
    }
}
