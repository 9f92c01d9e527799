//! The certificates of one small cluster (`parallax keys`): a certificate authority, host 1's
//! certificate and one for each worker, PEM files in one folder, made with `rcgen`.
//!
//! | file | what |
//! |---|---|
//! | `ca.pem` | the cluster's CA certificate (every process trusts exactly this CA) |
//! | `host.pem`, `host.key` | host 1: common name [`HOST_COMMON_NAME`] |
//! | `worker-K.pem`, `worker-K.key` | worker K (1..=N): common name `parallax-worker-K` |
//!
//! The CA's private key is not kept: no further certificate can be issued under this CA,
//! so a stolen folder cannot mint new identities (run `parallax keys --force` to make a new
//! cluster). Keys are ECDSA P-256; key files are created with mode 0600. Every file is
//! written to a temporary sibling and renamed. The common names are what Zenoh's access
//! control matches (`secure`): they name the role, and worker K's is the only identity
//! allowed to publish worker K's bands.

use std::io::Write;
use std::net::IpAddr;
use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, CertifiedIssuer, DistinguishedName, DnType,
    ExtendedKeyUsagePurpose, IsCa, KeyPair, KeyUsagePurpose, SanType,
};

/// Host 1's certificate common name.
pub const HOST_COMMON_NAME: &str = "parallax-host";
/// The CA's common name.
pub const CA_COMMON_NAME: &str = "parallax-cluster-ca";
/// Most workers one cluster's folder holds (as `parallax distributed --workers` allows 64
/// hosts, host 1 included).
pub const MAX_WORKERS: u64 = 63;
/// Names every certificate carries besides `--san`: the loopback names.
pub const DEFAULT_SANS: [&str; 3] = ["localhost", "127.0.0.1", "::1"];
/// Default validity, days.
pub const DEFAULT_VALID_DAYS: u32 = 3650;

/// Which process of the cluster a certificate names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// Host 1 (`parallax distributed`, the measuring side of `bench net`).
    Host,
    /// Worker K, K ≥ 1 (`parallax worker --id K`, the echo side of `bench net` is worker 1).
    Worker(u64),
}

impl Role {
    /// The certificate's common name: `parallax-host` or `parallax-worker-K`.
    pub fn common_name(self) -> String {
        match self {
            Role::Host => HOST_COMMON_NAME.to_string(),
            Role::Worker(k) => format!("parallax-worker-{k}"),
        }
    }
    /// The files' stem in the folder: `host` or `worker-K`.
    pub fn file_stem(self) -> String {
        match self {
            Role::Host => "host".to_string(),
            Role::Worker(k) => format!("worker-{k}"),
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Role::Host => write!(f, "host 1"),
            Role::Worker(k) => write!(f, "worker {k}"),
        }
    }
}

/// Why the cluster's certificates could not be made, written or found.
#[derive(Debug, thiserror::Error)]
pub enum CertError {
    #[error("--workers {0}: expected 1..={MAX_WORKERS}")]
    Workers(u64),
    #[error("--days {0}: expected 1..=36500")]
    Days(u32),
    #[error("--san `{name}`: {reason}")]
    San { name: String, reason: String },
    /// The folder already holds a cluster's files.
    #[error("{dir} already holds keys ({files}); give --force to replace them")]
    Exists { dir: PathBuf, files: String },
    #[error("{path}: {what}")]
    Io {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A TLS folder lacks a file this process needs.
    #[error("{path}: missing ({role}'s {what}; make the folder with `parallax keys --out DIR --workers N`)")]
    Missing {
        path: PathBuf,
        role: Role,
        what: &'static str,
    },
    /// rcgen refused to build or sign a certificate; its error is the source.
    #[error("making the {what} certificate")]
    Generate {
        what: String,
        #[source]
        source: rcgen::Error,
    },
}

/// What `parallax keys` makes.
#[derive(Clone, Debug)]
pub struct ClusterSpec {
    pub workers: u64,
    /// Extra subject alternative names (DNS names or IP addresses) of every certificate,
    /// besides [`DEFAULT_SANS`]: the addresses the host listens on beyond loopback.
    pub extra_sans: Vec<String>,
    pub valid_days: u32,
}

/// The paths of one role's files in a TLS folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    pub role: Role,
    pub ca: PathBuf,
    pub certificate: PathBuf,
    pub private_key: PathBuf,
}

impl Identity {
    /// `role`'s files in `dir` (not checked).
    pub fn in_dir(dir: &Path, role: Role) -> Self {
        let stem = role.file_stem();
        Self {
            role,
            ca: dir.join("ca.pem"),
            certificate: dir.join(format!("{stem}.pem")),
            private_key: dir.join(format!("{stem}.key")),
        }
    }

    /// [`Identity::in_dir`], each file checked to exist.
    pub fn load(dir: &Path, role: Role) -> Result<Self, CertError> {
        let id = Self::in_dir(dir, role);
        for (path, what) in [
            (&id.ca, "CA certificate"),
            (&id.certificate, "certificate"),
            (&id.private_key, "private key"),
        ] {
            if !path.is_file() {
                return Err(CertError::Missing {
                    path: path.clone(),
                    role,
                    what,
                });
            }
        }
        Ok(id)
    }
}

/// One file to write.
struct Output {
    path: PathBuf,
    text: String,
    secret: bool,
}

fn generate_err(what: &str) -> impl Fn(rcgen::Error) -> CertError + '_ {
    move |source| CertError::Generate {
        what: what.to_string(),
        source,
    }
}

fn validity(params: &mut CertificateParams, days: u32) {
    let now = time::OffsetDateTime::now_utc();
    // an hour back: a peer whose clock is a little behind still accepts the certificate
    params.not_before = now - time::Duration::hours(1);
    params.not_after = now + time::Duration::days(i64::from(days));
}

fn sans(spec: &ClusterSpec) -> Result<Vec<SanType>, CertError> {
    let mut out = Vec::new();
    for name in DEFAULT_SANS
        .iter()
        .map(|s| s.to_string())
        .chain(spec.extra_sans.iter().cloned())
    {
        let san = match name.parse::<IpAddr>() {
            Ok(ip) => SanType::IpAddress(ip),
            Err(_) => {
                let valid = !name.is_empty()
                    && name.len() <= 253
                    && name.split('.').all(|l| {
                        !l.is_empty()
                            && l.len() <= 63
                            && l.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
                    });
                if !valid {
                    return Err(CertError::San {
                        name,
                        reason: "neither an IP address nor a DNS name".into(),
                    });
                }
                SanType::DnsName(name.clone().try_into().map_err(|e: rcgen::Error| {
                    CertError::San {
                        name: name.clone(),
                        reason: e.to_string(),
                    }
                })?)
            }
        };
        if !out.contains(&san) {
            out.push(san);
        }
    }
    Ok(out)
}

/// Makes the CA and every certificate of `spec` in memory (PEM texts, in file order).
fn generate(dir: &Path, spec: &ClusterSpec) -> Result<Vec<Output>, CertError> {
    let ca_key = KeyPair::generate().map_err(generate_err("CA key"))?;
    let mut ca = CertificateParams::default();
    let mut dn = DistinguishedName::new();
    dn.push(DnType::CommonName, CA_COMMON_NAME);
    ca.distinguished_name = dn;
    // signs leaf certificates only
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    validity(&mut ca, spec.valid_days);
    let ca = CertifiedIssuer::self_signed(ca, ca_key).map_err(generate_err("CA"))?;
    let mut out = vec![Output {
        path: dir.join("ca.pem"),
        text: ca.pem(),
        secret: false,
    }];
    let names = sans(spec)?;
    let roles = std::iter::once(Role::Host).chain((1..=spec.workers).map(Role::Worker));
    for role in roles {
        let what = role.to_string();
        let key = KeyPair::generate().map_err(generate_err(&what))?;
        let mut params = CertificateParams::default();
        let mut dn = DistinguishedName::new();
        dn.push(DnType::CommonName, role.common_name());
        dn.push(DnType::OrganizationName, "parallax cluster");
        params.distinguished_name = dn;
        params.subject_alt_names = names.clone();
        params.is_ca = IsCa::ExplicitNoCa;
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        // Zenoh peers both listen and connect: each identity serves either end of a link.
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        params.use_authority_key_identifier_extension = true;
        validity(&mut params, spec.valid_days);
        let cert = params.signed_by(&key, &ca).map_err(generate_err(&what))?;
        let id = Identity::in_dir(dir, role);
        out.push(Output {
            path: id.certificate,
            text: cert.pem(),
            secret: false,
        });
        out.push(Output {
            path: id.private_key,
            text: key.serialize_pem(),
            secret: true,
        });
    }
    Ok(out)
}

/// Whether `name` is one of the files a cluster folder holds.
fn is_cluster_file(name: &str) -> bool {
    if matches!(name, "ca.pem" | "host.pem" | "host.key") {
        return true;
    }
    name.strip_prefix("worker-")
        .and_then(|r| r.strip_suffix(".pem").or_else(|| r.strip_suffix(".key")))
        .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
}

/// Cluster files already in `dir`, sorted.
fn existing(dir: &Path) -> Result<Vec<String>, CertError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(CertError::Io {
                path: dir.to_path_buf(),
                what: "reading the folder",
                source,
            })
        }
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| is_cluster_file(n))
        .collect();
    names.sort();
    Ok(names)
}

/// Writes `text` to `path` through a temporary sibling; a secret is created with mode 0600
/// from the start (never readable by others, not even before a chmod).
fn write_one(path: &Path, text: &str, secret: bool) -> Result<(), CertError> {
    let io = |what| {
        move |source| CertError::Io {
            path: path.to_path_buf(),
            what,
            source,
        }
    };
    let temporary = parallax_image::atomic::temporary_sibling(path);
    let mut open = std::fs::OpenOptions::new();
    open.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        open.mode(if secret { 0o600 } else { 0o644 });
    }
    let written = open.open(&temporary).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(io("writing")(e));
    }
    parallax_image::atomic::commit_temporary(&temporary, path).map_err(io("renaming into place"))
}

/// Makes a cluster's CA and certificates in `dir` (created if missing). Refuses a folder
/// that already holds cluster files unless `force`; with `force`, the old cluster's files
/// that the new one does not replace (workers beyond `spec.workers`) are removed. Returns
/// the files written.
pub fn write_cluster(
    dir: &Path,
    spec: &ClusterSpec,
    force: bool,
) -> Result<Vec<PathBuf>, CertError> {
    if spec.workers == 0 || spec.workers > MAX_WORKERS {
        return Err(CertError::Workers(spec.workers));
    }
    if spec.valid_days == 0 || spec.valid_days > 36_500 {
        return Err(CertError::Days(spec.valid_days));
    }
    let old = existing(dir)?;
    if !old.is_empty() && !force {
        return Err(CertError::Exists {
            dir: dir.to_path_buf(),
            files: old.join(", "),
        });
    }
    let outputs = generate(dir, spec)?;
    std::fs::create_dir_all(dir).map_err(|source| CertError::Io {
        path: dir.to_path_buf(),
        what: "creating the folder",
        source,
    })?;
    for o in &outputs {
        write_one(&o.path, &o.text, o.secret)?;
    }
    for name in old {
        let path = dir.join(&name);
        if !outputs.iter().any(|o| o.path == path) {
            std::fs::remove_file(&path).map_err(|source| CertError::Io {
                path: path.clone(),
                what: "removing the old cluster's file",
                source,
            })?;
        }
    }
    Ok(outputs.into_iter().map(|o| o.path).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(workers: u64) -> ClusterSpec {
        ClusterSpec {
            workers,
            extra_sans: vec!["198.18.0.1".into(), "robot.local".into()],
            valid_days: 30,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("plx-certs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_cluster_folder_has_every_file_and_refuses_overwrite() {
        let dir = scratch("all");
        let files = write_cluster(&dir, &spec(3), false).unwrap();
        assert_eq!(files.len(), 1 + 2 * 4);
        for role in [Role::Host, Role::Worker(1), Role::Worker(3)] {
            let id = Identity::load(&dir, role).unwrap();
            let pem = std::fs::read_to_string(&id.certificate).unwrap();
            assert!(pem.starts_with("-----BEGIN CERTIFICATE-----"), "{pem}");
            let key = std::fs::read_to_string(&id.private_key).unwrap();
            assert!(key.contains("PRIVATE KEY"));
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let mode = std::fs::metadata(&id.private_key)
                    .unwrap()
                    .permissions()
                    .mode();
                assert_eq!(mode & 0o777, 0o600, "{}", id.private_key.display());
            }
        }
        assert!(matches!(
            Identity::load(&dir, Role::Worker(4)),
            Err(CertError::Missing { .. })
        ));
        let before = std::fs::read(dir.join("host.key")).unwrap();
        assert!(matches!(
            write_cluster(&dir, &spec(2), false),
            Err(CertError::Exists { .. })
        ));
        assert_eq!(std::fs::read(dir.join("host.key")).unwrap(), before);
        // --force: a new cluster; worker 3 of the old one is gone
        write_cluster(&dir, &spec(2), true).unwrap();
        assert_ne!(std::fs::read(dir.join("host.key")).unwrap(), before);
        assert!(!dir.join("worker-3.pem").exists());
        assert!(!dir.join("worker-3.key").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_specs_are_refused_before_anything_is_written() {
        let dir = scratch("bad");
        assert!(matches!(
            write_cluster(&dir, &spec(0), false),
            Err(CertError::Workers(0))
        ));
        assert!(matches!(
            write_cluster(&dir, &spec(MAX_WORKERS + 1), false),
            Err(CertError::Workers(_))
        ));
        let mut s = spec(1);
        s.extra_sans.push("not a name!".into());
        assert!(matches!(
            write_cluster(&dir, &s, false),
            Err(CertError::San { .. })
        ));
        assert!(!dir.exists());
    }

    #[test]
    fn cluster_file_names() {
        assert!(is_cluster_file("worker-12.key"));
        assert!(is_cluster_file("ca.pem"));
        assert!(!is_cluster_file("worker-.pem"));
        assert!(!is_cluster_file("worker-1x.pem"));
        assert!(!is_cluster_file("notes.txt"));
        assert_eq!(Role::Worker(3).common_name(), "parallax-worker-3");
        assert_eq!(Role::Host.common_name(), HOST_COMMON_NAME);
    }
}
