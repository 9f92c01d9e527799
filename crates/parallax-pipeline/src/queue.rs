//! The bounded queue between two stages: `push` waits for room (nothing is lost, the
//! default), `push_dropping_oldest` makes room by dropping the oldest waiting item and
//! counts it (real time: a robot wants the newest frame, not a backlog).

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};

pub struct FrameQueue<T> {
    state: Mutex<State<T>>,
    changed: Condvar,
    capacity: usize,
}

struct State<T> {
    items: VecDeque<T>,
    closed: bool,
    dropped: usize,
}

impl<T> FrameQueue<T> {
    pub fn new(capacity: usize) -> Self {
        Self {
            state: Mutex::new(State {
                items: VecDeque::with_capacity(capacity.max(1)),
                closed: false,
                dropped: 0,
            }),
            changed: Condvar::new(),
            capacity: capacity.max(1),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        // a stage that panicked leaves the queue usable: the data is plain items
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Waits for room, then appends. Returns false when the queue was closed.
    pub fn push(&self, item: T) -> bool {
        let mut s = self.lock();
        while s.items.len() >= self.capacity && !s.closed {
            s = self.changed.wait(s).unwrap_or_else(|p| p.into_inner());
        }
        if s.closed {
            return false;
        }
        s.items.push_back(item);
        self.changed.notify_all();
        true
    }

    /// Appends at once, dropping the oldest waiting item when full (counted).
    pub fn push_dropping_oldest(&self, item: T) -> bool {
        let mut s = self.lock();
        if s.closed {
            return false;
        }
        if s.items.len() >= self.capacity {
            s.items.pop_front();
            s.dropped += 1;
        }
        s.items.push_back(item);
        self.changed.notify_all();
        true
    }

    /// The oldest item, waiting for one; `None` once closed and empty.
    pub fn pop(&self) -> Option<T> {
        let mut s = self.lock();
        loop {
            if let Some(item) = s.items.pop_front() {
                self.changed.notify_all();
                return Some(item);
            }
            if s.closed {
                return None;
            }
            s = self.changed.wait(s).unwrap_or_else(|p| p.into_inner());
        }
    }

    /// The oldest item if there is one, without waiting.
    pub fn try_pop(&self) -> Option<T> {
        let mut s = self.lock();
        let item = s.items.pop_front();
        if item.is_some() {
            self.changed.notify_all();
        }
        item
    }

    /// Appends when there is room and the queue is open; otherwise hands `item` back
    /// (a pool of buffers: one that does not fit is dropped by the caller, not waited for).
    pub fn offer(&self, item: T) -> Result<(), T> {
        let mut s = self.lock();
        if s.closed || s.items.len() >= self.capacity {
            return Err(item);
        }
        s.items.push_back(item);
        self.changed.notify_all();
        Ok(())
    }

    /// No more pushes; `pop` drains what is left.
    pub fn close(&self) {
        self.lock().closed = true;
        self.changed.notify_all();
    }

    /// Items dropped by `push_dropping_oldest`.
    pub fn dropped(&self) -> usize {
        self.lock().dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dropping_keeps_the_newest_and_counts() {
        let q = FrameQueue::new(2);
        for i in 0..5 {
            q.push_dropping_oldest(i);
        }
        q.close();
        assert_eq!(q.dropped(), 3);
        assert_eq!((q.pop(), q.pop(), q.pop()), (Some(3), Some(4), None));
    }

    #[test]
    fn offer_never_waits_and_try_pop_never_blocks() {
        let q = FrameQueue::new(1);
        assert_eq!(q.try_pop(), None);
        assert_eq!(q.offer(1), Ok(()));
        assert_eq!(q.offer(2), Err(2));
        assert_eq!(q.try_pop(), Some(1));
        q.close();
        assert_eq!(q.offer(3), Err(3));
        assert_eq!(q.dropped(), 0);
    }

    #[test]
    fn blocking_push_loses_nothing_across_threads() {
        let q = std::sync::Arc::new(FrameQueue::new(1));
        let producer = {
            let q = q.clone();
            std::thread::spawn(move || {
                for i in 0..100 {
                    q.push(i);
                }
                q.close();
            })
        };
        let got: Vec<i32> = std::iter::from_fn(|| q.pop()).collect();
        producer.join().unwrap();
        assert_eq!(got, (0..100).collect::<Vec<_>>());
        assert_eq!(q.dropped(), 0);
    }
}
