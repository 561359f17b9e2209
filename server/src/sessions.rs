//! The session registry. Each session keeps one ring buffer of its last messages, bounded in count
//! and in bytes, and every subscriber is a cursor into it: replay after a `Last-Event-ID` and live
//! delivery are the same read. So a session's memory is its ring whatever its subscribers do, and a
//! pusher never waits on a slow subscriber: one whose cursor the ring has left behind is told how
//! many messages it skipped and carries on from the oldest kept.
//!
//! A session has two secrets besides its id: the push key, which the phone's push URL carries, and
//! the view key, which the page's event stream carries. Knowing one does not give the other, and
//! the id alone gives neither.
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

/// Characters in a session id and in each key: 16 alphanumerics carry 95 random bits and need no
/// URL escaping.
const ID_CHARS: usize = 16;

fn random_token() -> String {
    rand::rng().sample_iter(Alphanumeric).take(ID_CHARS).map(char::from).collect()
}

/// Compares secrets in time that does not depend on where they first differ.
fn same_secret(given: &str, secret: &str) -> bool {
    given.len() == secret.len() && given.bytes().zip(secret.bytes()).fold(0, |differ, (a, b)| differ | (a ^ b)) == 0
}

/// A new session: its id and its two secrets.
#[derive(Debug, Clone)]
pub struct NewSession {
    pub id: String,
    pub push_key: String,
    pub view_key: String,
}

/// Which secret a request must carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Push,
    View,
}

/// Why a request to a session is refused.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    Unknown,
    WrongKey(Role),
    TooManySubscribers { max: usize },
}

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
    /// Creation or the last push.
    last_active: Instant,
    push_key: String,
    view_key: String,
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
    max_subscribers: usize,
}

impl Relay {
    pub fn new(config: &ServerConfig) -> Self {
        Self {
            sessions: Mutex::new(HashMap::new()),
            // A ring that keeps nothing would report every push as skipped.
            buffer_messages: config.buffer_messages.max(1),
            buffer_bytes: config.buffer_bytes,
            max_sessions: config.max_sessions,
            max_subscribers: config.max_subscribers,
        }
    }

    /// Opens a session: its random id and keys.
    pub fn create(&self) -> Result<NewSession, TooManySessions> {
        let mut sessions = self.lock();
        if sessions.len() >= self.max_sessions {
            return Err(TooManySessions { max: self.max_sessions });
        }
        let id = loop {
            let candidate = random_token();
            if !sessions.contains_key(&candidate) {
                break candidate;
            }
        };
        let new = NewSession { id, push_key: random_token(), view_key: random_token() };
        let session = Session {
            next_seq: 1,
            recent: VecDeque::new(),
            recent_bytes: 0,
            newest: watch::Sender::new(0),
            last_active: Instant::now(),
            push_key: new.push_key.clone(),
            view_key: new.view_key.clone(),
        };
        sessions.insert(new.id.clone(), session);
        Ok(new)
    }

    /// Whether `key` is the session's secret for `role`.
    pub fn check(&self, id: &str, role: Role, key: &str) -> Result<(), Refusal> {
        let sessions = self.lock();
        let session = sessions.get(id).ok_or(Refusal::Unknown)?;
        let secret = match role {
            Role::Push => &session.push_key,
            Role::View => &session.view_key,
        };
        if same_secret(key, secret) { Ok(()) } else { Err(Refusal::WrongKey(role)) }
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
    /// next message on), unless the session has its most subscribers already.
    pub fn subscribe(self: &Arc<Self>, id: &str, after: Option<u64>) -> Result<Subscription, Refusal> {
        let sessions = self.lock();
        let session = sessions.get(id).ok_or(Refusal::Unknown)?;
        if session.newest.receiver_count() >= self.max_subscribers {
            return Err(Refusal::TooManySubscribers { max: self.max_subscribers });
        }
        let newest = session.next_seq - 1;
        Ok(Subscription {
            relay: Arc::clone(self),
            id: id.to_owned(),
            // A Last-Event-ID from beyond the newest message would hide the next ones.
            after: after.map_or(newest, |after| after.min(newest)),
            unsent: VecDeque::new(),
            newest: session.newest.subscribe(),
        })
    }

    /// Drops the sessions that have had no push for `idle`, watched or not (their event streams
    /// end); returns how many.
    pub fn drop_idle(&self, idle: Duration) -> usize {
        let now = Instant::now();
        let mut sessions = self.lock();
        let before = sessions.len();
        sessions.retain(|_, session| now.duration_since(session.last_active) < idle);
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
