//! Zenoh key expressions of the distributed engine, all under one prefix.

/// The prefix used unless one is given (`--key-prefix`).
pub const DEFAULT_KEY_PREFIX: &str = "parallax/stereo";

/// Key expressions under `prefix`.
#[derive(Clone, Debug)]
pub struct Keys {
    prefix: String,
}

impl Default for Keys {
    fn default() -> Self {
        Self::new(DEFAULT_KEY_PREFIX)
    }
}

impl Keys {
    pub fn new(prefix: impl Into<String>) -> Self {
        Self {
            prefix: prefix.into().trim_end_matches('/').to_string(),
        }
    }
    pub fn prefix(&self) -> &str {
        &self.prefix
    }
    /// Host 1 publishes worker `id`'s rows of each stereo pair here.
    pub fn pair(&self, id: u64) -> String {
        format!("{}/pair/{id}", self.prefix)
    }
    /// Worker `id` publishes its bands here.
    pub fn band(&self, id: u64) -> String {
        format!("{}/band/{id}", self.prefix)
    }
    /// All bands.
    pub fn bands(&self) -> String {
        format!("{}/band/*", self.prefix)
    }
    /// Worker `id`'s liveliness token.
    pub fn worker(&self, id: u64) -> String {
        format!("{}/worker/{id}", self.prefix)
    }
    /// All workers' liveliness tokens.
    pub fn workers(&self) -> String {
        format!("{}/worker/*", self.prefix)
    }
    /// Latency probes for worker `id`.
    pub fn probe(&self, id: u64) -> String {
        format!("{}/probe/{id}", self.prefix)
    }
    /// Worker `id`'s probe replies.
    pub fn probe_reply(&self, id: u64) -> String {
        format!("{}/probe_reply/{id}", self.prefix)
    }
    /// All probe replies.
    pub fn probe_replies(&self) -> String {
        format!("{}/probe_reply/*", self.prefix)
    }
    /// Ping-pong benchmark: requests.
    pub fn ping(&self) -> String {
        format!("{}/bench/ping", self.prefix)
    }
    /// Ping-pong benchmark: echoes.
    pub fn pong(&self) -> String {
        format!("{}/bench/pong", self.prefix)
    }
}

/// The worker id at the end of a key (`…/worker/17` → 17).
pub fn id_of_key(key: &str) -> Option<u64> {
    key.rsplit('/').next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_parse_from_keys() {
        let k = Keys::new("a/b/");
        assert_eq!(k.worker(17), "a/b/worker/17");
        assert_eq!(id_of_key(&k.worker(17)), Some(17));
        assert_eq!(id_of_key("a/b/worker/x"), None);
    }
}
