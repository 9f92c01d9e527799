//! The secure mode (`--tls DIR`): Zenoh's TLS links with mutual certificates and Zenoh's
//! access control, configured from one cluster folder ([`crate::certs`]).
//!
//! - **TLS, both ways**: every process presents its own certificate and accepts only peers
//!   whose certificate the folder's CA signed (`enable_mtls`, `root_ca_certificate`); the
//!   connecting side also checks that the listener's certificate names the address it dialled
//!   (`verify_name_on_connect`). A peer without a certificate, or with one from another CA,
//!   never gets a session.
//! - **Access control, default deny**: each process allows, per remote common name, only the
//!   messages of [`Grant`]s (e.g. only `parallax-host` may put on `…/pair/K`, only
//!   `parallax-worker-K` on `…/band/K`); everything else (other keys, other message kinds,
//!   queries, the admin space) is dropped by Zenoh on ingress and egress.

use serde_json::json;

use crate::certs::{Identity, Role, MAX_WORKERS};
use crate::error::TransportError;
use crate::keys::Keys;

/// One permitted flow between two roles.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Grant {
    /// `publisher` puts on `key`; `subscriber` declares a subscriber on `sub_key` (which
    /// includes `key`).
    Put {
        publisher: Role,
        subscriber: Role,
        key: String,
        sub_key: String,
    },
    /// `holder` declares a liveliness token on `key`; `watcher` watches (and queries)
    /// `watch_key` (which includes `key`).
    Token {
        holder: Role,
        watcher: Role,
        key: String,
        watch_key: String,
    },
}

/// The flows of distributed stereo for `own`: host 1 with workers 1..=[`MAX_WORKERS`] (only
/// certificates the CA issued can present those names), or worker K with host 1.
pub fn stereo_grants(keys: &Keys, own: Role) -> Vec<Grant> {
    let workers: Vec<u64> = match own {
        Role::Host => (1..=MAX_WORKERS).collect(),
        Role::Worker(k) => vec![k],
    };
    let mut g = Vec::new();
    for k in workers {
        let w = Role::Worker(k);
        let put = |publisher, subscriber, key: String, sub_key: String| Grant::Put {
            publisher,
            subscriber,
            key,
            sub_key,
        };
        g.push(put(Role::Host, w, keys.pair(k), keys.pair(k)));
        g.push(put(Role::Host, w, keys.probe(k), keys.probe(k)));
        g.push(put(w, Role::Host, keys.band(k), keys.bands()));
        g.push(put(
            w,
            Role::Host,
            keys.probe_reply(k),
            keys.probe_replies(),
        ));
        g.push(Grant::Token {
            holder: w,
            watcher: Role::Host,
            key: keys.worker(k),
            watch_key: keys.workers(),
        });
    }
    g
}

/// The flows of `bench net`'s ping-pong: host 1 measures, worker 1 echoes.
pub fn bench_grants(keys: &Keys) -> Vec<Grant> {
    let echo = Role::Worker(1);
    vec![
        Grant::Put {
            publisher: Role::Host,
            subscriber: echo,
            key: keys.ping(),
            sub_key: keys.ping(),
        },
        Grant::Put {
            publisher: echo,
            subscriber: Role::Host,
            key: keys.pong(),
            sub_key: keys.pong(),
        },
    ]
}

/// What a process needs to open a secure session.
#[derive(Clone, Debug)]
pub struct SecureOptions {
    pub identity: Identity,
    /// Everything else is denied.
    pub grants: Vec<Grant>,
}

/// (flow, message, key) allowed towards one remote role.
type Permit = (&'static str, &'static str, String);

fn permits(own: Role, grants: &[Grant]) -> Vec<(Role, Permit)> {
    let mut out = Vec::new();
    for g in grants {
        match g {
            Grant::Put {
                publisher,
                subscriber,
                key,
                sub_key,
            } => {
                if *publisher == own {
                    out.push((*subscriber, ("egress", "put", key.clone())));
                    out.push((
                        *subscriber,
                        ("ingress", "declare_subscriber", sub_key.clone()),
                    ));
                }
                if *subscriber == own {
                    out.push((*publisher, ("ingress", "put", key.clone())));
                    out.push((
                        *publisher,
                        ("egress", "declare_subscriber", sub_key.clone()),
                    ));
                }
            }
            Grant::Token {
                holder,
                watcher,
                key,
                watch_key,
            } => {
                if *holder == own {
                    out.push((*watcher, ("egress", "liveliness_token", key.clone())));
                    for m in ["declare_liveliness_subscriber", "liveliness_query"] {
                        out.push((*watcher, ("ingress", m, watch_key.clone())));
                    }
                }
                if *watcher == own {
                    out.push((*holder, ("ingress", "liveliness_token", key.clone())));
                    for m in ["declare_liveliness_subscriber", "liveliness_query"] {
                        out.push((*holder, ("egress", m, watch_key.clone())));
                    }
                }
            }
        }
    }
    out
}

impl SecureOptions {
    /// The TLS and access-control settings, `(key, json5)` pairs for `zenoh::Config`.
    pub fn settings(&self) -> Result<Vec<(String, String)>, TransportError> {
        let path = |p: &std::path::Path| -> Result<String, TransportError> {
            let abs = std::path::absolute(p)
                .map_err(|e| TransportError::io(format!("resolving {}", p.display()), e))?;
            abs.to_str()
                .map(|s| format!("{s:?}"))
                .ok_or_else(|| TransportError::Invalid(format!("{}: not UTF-8", abs.display())))
        };
        let id = &self.identity;
        let tls = "transport/link/tls";
        let mut kv = vec![
            (format!("{tls}/root_ca_certificate"), path(&id.ca)?),
            (format!("{tls}/listen_certificate"), path(&id.certificate)?),
            (format!("{tls}/listen_private_key"), path(&id.private_key)?),
            (format!("{tls}/connect_certificate"), path(&id.certificate)?),
            (format!("{tls}/connect_private_key"), path(&id.private_key)?),
            (format!("{tls}/enable_mtls"), "true".into()),
            (format!("{tls}/verify_name_on_connect"), "true".into()),
            (format!("{tls}/close_link_on_expiration"), "true".into()),
        ];
        kv.push(("access_control".into(), self.access_control().to_string()));
        Ok(kv)
    }

    /// Zenoh's `access_control` section: default deny, one subject per remote common name,
    /// one rule per (remote, flow, message) with the keys it may carry.
    pub fn access_control(&self) -> serde_json::Value {
        let own = self.identity.role;
        let mut by_remote: std::collections::BTreeMap<
            Role,
            std::collections::BTreeMap<(&str, &str), Vec<String>>,
        > = Default::default();
        for (remote, (flow, message, key)) in permits(own, &self.grants) {
            let keys = by_remote
                .entry(remote)
                .or_default()
                .entry((flow, message))
                .or_default();
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
        let mut rules = Vec::new();
        let mut subjects = Vec::new();
        let mut policies = Vec::new();
        for (remote, by_kind) in &by_remote {
            let stem = remote.file_stem();
            let mut ids = Vec::new();
            for ((flow, message), keys) in by_kind {
                let id = format!("{stem}-{flow}-{message}");
                rules.push(json!({
                    "id": id,
                    "messages": [message],
                    "flows": [flow],
                    "permission": "allow",
                    "key_exprs": keys,
                }));
                ids.push(id);
            }
            subjects.push(json!({ "id": stem, "cert_common_names": [remote.common_name()] }));
            policies
                .push(json!({ "id": format!("{stem}-policy"), "rules": ids, "subjects": [stem] }));
        }
        json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": rules,
            "subjects": subjects,
            "policies": policies,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn options(role: Role, grants: Vec<Grant>) -> SecureOptions {
        SecureOptions {
            identity: Identity::in_dir(Path::new("/tmp/x"), role),
            grants,
        }
    }

    fn rule<'a>(acl: &'a serde_json::Value, id: &str) -> Option<&'a serde_json::Value> {
        acl["rules"].as_array()?.iter().find(|r| r["id"] == id)
    }

    #[test]
    fn each_worker_may_publish_only_its_own_band() {
        let keys = Keys::default();
        let host = options(Role::Host, stereo_grants(&keys, Role::Host)).access_control();
        assert_eq!(host["default_permission"], "deny");
        let in_put = rule(&host, "worker-3-ingress-put").unwrap();
        assert_eq!(
            in_put["key_exprs"],
            json!([keys.band(3), keys.probe_reply(3)])
        );
        let out_put = rule(&host, "worker-3-egress-put").unwrap();
        assert_eq!(out_put["key_exprs"], json!([keys.pair(3), keys.probe(3)]));
        let subjects = host["subjects"].as_array().unwrap();
        assert_eq!(subjects.len(), MAX_WORKERS as usize);
        assert!(subjects
            .iter()
            .all(|s| s["cert_common_names"][0] != "parallax-host"));

        let worker =
            options(Role::Worker(3), stereo_grants(&keys, Role::Worker(3))).access_control();
        let subjects = worker["subjects"].as_array().unwrap();
        assert_eq!(subjects.len(), 1);
        assert_eq!(subjects[0]["cert_common_names"][0], "parallax-host");
        assert_eq!(
            rule(&worker, "host-ingress-put").unwrap()["key_exprs"],
            json!([keys.pair(3), keys.probe(3)])
        );
        assert_eq!(
            rule(&worker, "host-egress-liveliness_token").unwrap()["key_exprs"],
            json!([keys.worker(3)])
        );
        // nothing of any other worker's keys
        let text = worker.to_string();
        assert!(!text.contains(&keys.band(2)), "{text}");
    }

    #[test]
    fn settings_are_accepted_by_zenoh() {
        let keys = Keys::default();
        for (role, grants) in [
            (Role::Host, stereo_grants(&keys, Role::Host)),
            (Role::Worker(1), bench_grants(&keys)),
        ] {
            let mut config = zenoh::Config::default();
            for (k, v) in options(role, grants).settings().unwrap() {
                config
                    .insert_json5(&k, &v)
                    .unwrap_or_else(|e| panic!("{k} = {v}: {e}"));
            }
        }
    }
}
