//! The `listen` certificate: self-signed, made once, kept in the user's data folder.
//!
//! Browsers give the Geolocation API only to secure contexts, so the page is served over
//! HTTPS. A self-signed certificate costs one "proceed anyway" per phone; keeping it across
//! runs keeps that to once. It names the laptop's LAN addresses, `localhost` and
//! `HOSTNAME.local`, is valid for 824 days (iOS refuses longer-lived server certificates a
//! user installs: at most 825 days) and carries `serverAuth`. The key is ECDSA P-256.
//!
//! Files in the folder: `cert.pem`, `key.pem` (mode 0600) and `cert.json` (the names and the
//! expiry, so a reused certificate can be checked without an X.509 parser). A certificate
//! that expires within [`RENEW_BEFORE_DAYS`] or cannot be read is made anew.

use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rcgen::{
    CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, KeyPair, KeyUsagePurpose,
};
use serde::{Deserialize, Serialize};
use tokio_rustls::rustls;
use tokio_rustls::rustls::pki_types::pem::PemObject;
use tokio_rustls::rustls::pki_types::{CertificateDer, PrivateKeyDer};

/// Validity of a new certificate. iOS: "TLS server certificates must have a validity period
/// of 825 days or fewer" (Apple, "Requirements for trusted certificates in iOS 13").
pub const VALIDITY_DAYS: i64 = 824;
/// A certificate this close to its end is replaced at start.
pub const RENEW_BEFORE_DAYS: i64 = 7;

const CERT_FILE: &str = "cert.pem";
const KEY_FILE: &str = "key.pem";
const META_FILE: &str = "cert.json";

#[derive(Debug, thiserror::Error)]
pub enum TlsError {
    #[error("no folder for the TLS certificate: set XDG_DATA_HOME or HOME, or pass --tls-dir")]
    NoDataDir,
    #[error("TLS certificate folder {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("making the TLS certificate: {0}")]
    Generate(#[from] rcgen::Error),
    #[error("setting up TLS: {0}")]
    Rustls(#[from] rustls::Error),
}

/// What [`load_or_create`] found or made.
pub struct TlsIdentity {
    /// The server configuration (ring provider, HTTP/1.1 by ALPN).
    pub config: Arc<rustls::ServerConfig>,
    pub cert_path: PathBuf,
    /// SHA-256 of the DER certificate, as browsers show it (`AB:CD:…`).
    pub fingerprint_sha256: String,
    /// `true` when made on this start, `false` when reused.
    pub created: bool,
    /// Names in the certificate.
    pub names: Vec<String>,
    /// Names the certificate should have for this start but does not (a new network).
    pub missing_names: Vec<String>,
}

impl std::fmt::Debug for TlsIdentity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TlsIdentity")
            .field("cert_path", &self.cert_path)
            .field("fingerprint_sha256", &self.fingerprint_sha256)
            .field("created", &self.created)
            .finish_non_exhaustive()
    }
}

#[derive(Serialize, Deserialize)]
struct Meta {
    names: Vec<String>,
    not_after_unix_s: i64,
}

/// `$XDG_DATA_HOME/evshadow/tls`, else `~/.local/share/evshadow/tls` (`%APPDATA%` on Windows).
#[must_use]
pub fn default_tls_dir() -> Option<PathBuf> {
    // Absolute paths only, as the XDG Base Directory specification requires.
    let absolute = |k: &str| {
        std::env::var_os(k)
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
    };
    let base = absolute("XDG_DATA_HOME")
        .or_else(|| absolute("HOME").map(|h| h.join(".local").join("share")))
        .or_else(|| absolute("APPDATA"))?;
    Some(base.join("evshadow").join("tls"))
}

/// The names a certificate for this machine carries: `localhost`, `HOSTNAME.local` (mDNS),
/// the loopback addresses and `addresses` (the LAN addresses the URLs name).
#[must_use]
pub fn subject_names(addresses: &[IpAddr]) -> Vec<String> {
    let mut names = vec!["localhost".to_owned()];
    if let Some(h) = hostname() {
        names.push(format!("{h}.local"));
    }
    names.push("127.0.0.1".to_owned());
    names.push("::1".to_owned());
    for a in addresses {
        let s = a.to_string();
        if !a.is_unspecified() && !names.contains(&s) {
            names.push(s);
        }
    }
    names
}

/// The machine's host name as a DNS label (first label only, lowercase), if it has one.
fn hostname() -> Option<String> {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())?;
    let label = raw.trim().split('.').next()?.to_ascii_lowercase();
    let ok = !label.is_empty()
        && label.len() <= 63
        && label
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-')
        && !label.starts_with('-')
        && !label.ends_with('-');
    ok.then_some(label)
}

/// Reuses the certificate in `dir` if it is readable and not about to expire, else makes one
/// for `names`. The folder is created (mode 0700 on Unix).
pub fn load_or_create(dir: &Path, names: &[String]) -> Result<TlsIdentity, TlsError> {
    let now_s = time::OffsetDateTime::now_utc().unix_timestamp();
    let (certs, key, meta, created) = match load(dir) {
        Some((certs, key, meta)) if meta.not_after_unix_s - now_s > RENEW_BEFORE_DAYS * 86_400 => {
            (certs, key, meta, false)
        }
        _ => {
            let (certs, key, meta) = create(dir, names)?;
            (certs, key, meta, true)
        }
    };
    let fingerprint_sha256 = fingerprint(&certs[0]);
    let missing_names = names
        .iter()
        .filter(|n| !meta.names.contains(n))
        .cloned()
        .collect();
    // ring, not aws-lc: no C/CMake build of aws-lc on a 2-core CI. rustls deprecates ring's
    // provider only for lacking post-quantum key exchange, which the LAN link can do without.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let mut config = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()?
        .with_no_client_auth()
        .with_single_cert(certs, key)?;
    // The server speaks HTTP/1.1 only (WebSocket upgrade, POST, the page).
    config.alpn_protocols = vec![b"http/1.1".to_vec()];
    Ok(TlsIdentity {
        config: Arc::new(config),
        cert_path: dir.join(CERT_FILE),
        fingerprint_sha256,
        created,
        names: meta.names,
        missing_names,
    })
}

type Loaded = (Vec<CertificateDer<'static>>, PrivateKeyDer<'static>, Meta);

fn load(dir: &Path) -> Option<Loaded> {
    let certs: Vec<_> = CertificateDer::pem_file_iter(dir.join(CERT_FILE))
        .ok()?
        .collect::<Result<_, _>>()
        .ok()?;
    let key = PrivateKeyDer::from_pem_file(dir.join(KEY_FILE)).ok()?;
    let meta: Meta = serde_json::from_slice(&std::fs::read(dir.join(META_FILE)).ok()?).ok()?;
    (!certs.is_empty()).then_some((certs, key, meta))
}

fn create(dir: &Path, names: &[String]) -> Result<Loaded, TlsError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| TlsError::Io { path, source }
    };
    let mut params = CertificateParams::new(names.to_vec())?;
    let mut dn = DistinguishedName::new();
    dn.push(DnType::CommonName, "evshadow listen (self-signed)");
    params.distinguished_name = dn;
    // An hour back: a phone whose clock is a little behind must not see "not yet valid".
    let not_before = time::OffsetDateTime::now_utc() - time::Duration::hours(1);
    params.not_before = not_before;
    params.not_after = not_before + time::Duration::days(VALIDITY_DAYS);
    params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    params.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth];
    let key_pair = KeyPair::generate()?;
    let cert = params.self_signed(&key_pair)?;
    let meta = Meta {
        names: names.to_vec(),
        not_after_unix_s: params.not_after.unix_timestamp(),
    };

    create_private_dir(dir).map_err(io(dir))?;
    let key_path = dir.join(KEY_FILE);
    write_private(&key_path, key_pair.serialize_pem().as_bytes()).map_err(io(&key_path))?;
    let cert_path = dir.join(CERT_FILE);
    std::fs::write(&cert_path, cert.pem()).map_err(io(&cert_path))?;
    let meta_path = dir.join(META_FILE);
    let meta_json = serde_json::to_vec_pretty(&meta).unwrap_or_default();
    std::fs::write(&meta_path, meta_json).map_err(io(&meta_path))?;
    let key = PrivateKeyDer::try_from(key_pair.serialize_der())
        .map_err(|e| TlsError::Rustls(rustls::Error::General(e.to_owned())))?;
    Ok((vec![cert.der().clone()], key, meta))
}

fn create_private_dir(dir: &Path) -> std::io::Result<()> {
    let mut b = std::fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        b.mode(0o700);
    }
    b.create(dir)
}

/// The private key is readable by its owner only.
fn write_private(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    o.open(path)?.write_all(bytes)
}

/// SHA-256 of a DER certificate as colon-separated upper-case hex pairs.
#[must_use]
pub fn fingerprint(cert: &[u8]) -> String {
    let digest = ring::digest::digest(&ring::digest::SHA256, cert);
    let hex: Vec<String> = digest.as_ref().iter().map(|b| format!("{b:02X}")).collect();
    hex.join(":")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprint_is_sha256_of_the_der() {
        // FIPS 180-2 appendix B.1: SHA-256("abc") = ba7816bf 8f01cfea 414140de 5dae2223 …
        let f = fingerprint(b"abc");
        assert!(
            f.starts_with("BA:78:16:BF:8F:01:CF:EA:41:41:40:DE:5D:AE:22:23"),
            "{f}"
        );
        assert_eq!(f.len(), 32 * 3 - 1);
    }

    #[test]
    fn names_cover_loopback_lan_and_mdns() {
        let lan: IpAddr = "192.168.1.20".parse().expect("ip");
        let names = subject_names(&[lan, "0.0.0.0".parse().expect("ip")]);
        assert_eq!(names[0], "localhost");
        assert!(names.contains(&"127.0.0.1".to_owned()));
        assert!(names.contains(&"192.168.1.20".to_owned()));
        assert!(!names.contains(&"0.0.0.0".to_owned()));
        if let Some(h) = hostname() {
            assert!(names.contains(&format!("{h}.local")));
        }
    }

    #[test]
    fn a_certificate_is_made_once_then_reused() {
        let dir = std::env::temp_dir().join(format!("evshadow-tls-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let names = subject_names(&["10.1.2.3".parse().expect("ip")]);
        let a = load_or_create(&dir, &names).expect("made");
        assert!(a.created && a.missing_names.is_empty());
        let b = load_or_create(&dir, &names).expect("reused");
        assert!(!b.created);
        assert_eq!(a.fingerprint_sha256, b.fingerprint_sha256);
        // A new network: the same certificate, the new address reported as missing.
        let moved = subject_names(&["10.9.9.9".parse().expect("ip")]);
        let c = load_or_create(&dir, &moved).expect("reused");
        assert!(!c.created);
        assert_eq!(c.missing_names, vec!["10.9.9.9".to_owned()]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(dir.join(KEY_FILE))
                .expect("key")
                .permissions()
                .mode();
            assert_eq!(mode & 0o077, 0, "key readable by others: {mode:o}");
        }
        // A damaged file: made anew rather than failing the start.
        std::fs::write(dir.join(KEY_FILE), "garbage").expect("write");
        let d = load_or_create(&dir, &names).expect("remade");
        assert!(d.created);
        assert_ne!(d.fingerprint_sha256, a.fingerprint_sha256);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
