//! The bridge's MAVLink link: `udpin:ADDR:PORT` (listen; answer each system at the address it
//! last sent from), `udpout:HOST:PORT` (send to one address), `tcp:HOST:PORT` (a client) or
//! `serial:DEVICE:BAUD` (raw 8N1). A reader thread frames what arrives ([`super::frame`]) and
//! reports it; a TCP connection or serial device that fails is opened again with a growing
//! back-off (0.5 s to 5 s), and a link silent for [`SILENCE`] is reported down until data
//! arrives again, so a dropped connection never ends the bridge.

use std::collections::HashMap;
use std::fmt;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::frame::{Decoded, Decoder};

/// A link with no byte received for this long is reported down.
pub const SILENCE: Duration = Duration::from_secs(3);
/// How long a blocking read waits before the reader checks for silence.
const READ_TIMEOUT: Duration = Duration::from_millis(200);
/// First and longest wait before opening a failed connection again.
const BACKOFF: (Duration, Duration) = (Duration::from_millis(500), Duration::from_secs(5));
/// Longest wait for a TCP connection to be accepted.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);

/// Where the link goes, as `--connect` gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Listen for UDP on this address.
    UdpIn(String),
    /// Send UDP to this address (and listen on an ephemeral port).
    UdpOut(String),
    /// Connect to this TCP address.
    Tcp(String),
    /// A serial device at a baud rate.
    Serial {
        /// Device path, e.g. `/dev/ttyUSB0`.
        device: PathBuf,
        /// Baud rate.
        baud: u32,
    },
}

/// The accepted `--connect` forms.
pub const ENDPOINT_FORMS: &str =
    "udpin:ADDR:PORT, udpout:HOST:PORT, tcp:HOST:PORT or serial:DEVICE:BAUD";

impl FromStr for Endpoint {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("`{s}` is not one of {ENDPOINT_FORMS}");
        let (kind, rest) = s.split_once(':').ok_or_else(bad)?;
        let host_port = |rest: &str| -> Result<String, String> {
            match rest.rsplit_once(':') {
                Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                    Ok(rest.to_string())
                }
                _ => Err(bad()),
            }
        };
        match kind {
            "udpin" => Ok(Endpoint::UdpIn(host_port(rest)?)),
            "udpout" => Ok(Endpoint::UdpOut(host_port(rest)?)),
            "tcp" => Ok(Endpoint::Tcp(host_port(rest)?)),
            "serial" => {
                let (device, baud) = rest.rsplit_once(':').ok_or_else(bad)?;
                let baud: u32 = baud.parse().map_err(|_| bad())?;
                if device.is_empty() || serial::speed(baud).is_none() {
                    return Err(format!(
                        "`{s}`: the baud rate must be one of {}",
                        serial::BAUDS.map(|(b, _)| b.to_string()).join(", ")
                    ));
                }
                Ok(Endpoint::Serial {
                    device: device.into(),
                    baud,
                })
            }
            _ => Err(bad()),
        }
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Endpoint::UdpIn(a) => write!(f, "udpin:{a}"),
            Endpoint::UdpOut(a) => write!(f, "udpout:{a}"),
            Endpoint::Tcp(a) => write!(f, "tcp:{a}"),
            Endpoint::Serial { device, baud } => write!(f, "serial:{}:{baud}", device.display()),
        }
    }
}

/// What the reader reports.
#[derive(Debug)]
pub enum LinkEvent {
    /// The link carries data (again): the peer or device.
    Up(String),
    /// The link went down: why.
    Down(String),
    /// Something decoded from the bytes received.
    Decoded(Decoded),
}

/// Where sent bytes go.
enum Writer {
    /// Not connected.
    None,
    /// A UDP socket: to a fixed address (udpout), or to the address each system last sent from
    /// (udpin; the most recent sender for a system not heard yet).
    Udp {
        socket: UdpSocket,
        fixed: Option<SocketAddr>,
        peers: HashMap<u8, SocketAddr>,
        last: Option<SocketAddr>,
    },
    /// A TCP stream or a serial device.
    Stream(Box<dyn Write + Send>),
}

/// An open link: send with [`Link::send`]; received data goes to the reader's callback.
pub struct Link {
    writer: Mutex<Writer>,
}

impl fmt::Debug for Link {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Link")
    }
}

/// The reader's callback.
pub type OnEvent = Box<dyn Fn(LinkEvent) + Send>;

impl Link {
    /// Open `endpoint` and start its reader thread, which calls `on_event` for everything it
    /// sees. A UDP address that cannot be bound is an error; a TCP peer or serial device that
    /// is not there yet is retried by the reader.
    pub fn open(endpoint: &Endpoint, on_event: OnEvent) -> io::Result<Arc<Link>> {
        let link = Arc::new(Link {
            writer: Mutex::new(Writer::None),
        });
        match endpoint {
            Endpoint::UdpIn(addr) | Endpoint::UdpOut(addr) => {
                let (socket, fixed) = match endpoint {
                    Endpoint::UdpIn(_) => (UdpSocket::bind(resolve(addr)?)?, None),
                    _ => {
                        let to = resolve(addr)?;
                        let any: SocketAddr = if to.is_ipv4() {
                            ([0, 0, 0, 0], 0).into()
                        } else {
                            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                        };
                        (UdpSocket::bind(any)?, Some(to))
                    }
                };
                socket.set_read_timeout(Some(READ_TIMEOUT))?;
                let reader = socket.try_clone()?;
                *link.lock() = Writer::Udp {
                    socket,
                    fixed,
                    peers: HashMap::new(),
                    last: None,
                };
                let l = link.clone();
                std::thread::spawn(move || l.read_udp(reader, on_event));
            }
            Endpoint::Tcp(addr) => {
                let (l, addr) = (link.clone(), addr.clone());
                std::thread::spawn(move || {
                    l.reconnecting(true, &on_event, || {
                        let stream = TcpStream::connect_timeout(&resolve(&addr)?, CONNECT_TIMEOUT)?;
                        stream.set_read_timeout(Some(READ_TIMEOUT))?;
                        stream.set_nodelay(true)?;
                        let writer: Box<dyn Write + Send> = Box::new(stream.try_clone()?);
                        Ok((
                            Box::new(stream) as Box<dyn Read + Send>,
                            writer,
                            addr.clone(),
                        ))
                    })
                });
            }
            Endpoint::Serial { device, baud } => {
                let (l, device, baud) = (link.clone(), device.clone(), *baud);
                std::thread::spawn(move || {
                    l.reconnecting(false, &on_event, || {
                        let file = serial::open(&device, baud)?;
                        let writer: Box<dyn Write + Send> = Box::new(file.try_clone()?);
                        Ok((
                            Box::new(file) as Box<dyn Read + Send>,
                            writer,
                            format!("{} at {baud} baud", device.display()),
                        ))
                    })
                });
            }
        }
        Ok(link)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Writer> {
        self.writer.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Send one frame to system `to` (every known peer for `None`). Nothing is sent, without
    /// error, while the link is down or no UDP peer is known yet.
    pub fn send(&self, to: Option<u8>, frame: &[u8]) -> io::Result<()> {
        match &mut *self.lock() {
            Writer::None => Ok(()),
            Writer::Udp {
                socket,
                fixed,
                peers,
                last,
            } => {
                let mut targets: Vec<SocketAddr> = match (fixed, to) {
                    (Some(addr), _) => vec![*addr],
                    (None, Some(sys)) => peers
                        .get(&sys)
                        .or(last.as_ref())
                        .copied()
                        .into_iter()
                        .collect(),
                    (None, None) => peers.values().copied().collect(),
                };
                targets.sort();
                targets.dedup();
                for addr in targets {
                    socket.send_to(frame, addr)?;
                }
                Ok(())
            }
            Writer::Stream(w) => w.write_all(frame),
        }
    }

    fn read_udp(&self, socket: UdpSocket, on_event: OnEvent) {
        let mut decoder = Decoder::default();
        let mut buf = vec![0u8; 65_536];
        let mut liveness = Liveness::new(false);
        loop {
            match socket.recv_from(&mut buf) {
                Ok((n, from)) => {
                    if liveness.data() {
                        on_event(LinkEvent::Up(format!("udp peer {from}")));
                    }
                    decoder.push(&buf[..n]);
                    for d in decoder.drain(true) {
                        if let Decoded::Message(h, _) = &d {
                            self.heard(h.system_id, from);
                        }
                        on_event(LinkEvent::Decoded(d));
                    }
                }
                Err(e) if is_timeout(&e) => {}
                Err(e) => {
                    // E.g. ECONNREFUSED on loopback once the peer's port is closed.
                    if liveness.down() {
                        on_event(LinkEvent::Down(format!("udp: {e}")));
                    }
                    std::thread::sleep(READ_TIMEOUT);
                }
            }
            liveness.check_silence(&on_event);
        }
    }

    /// Remember where system `sys` sent from (udpin answers it there).
    fn heard(&self, sys: u32, from: SocketAddr) {
        if let (Writer::Udp { peers, last, .. }, Ok(sys)) = (&mut *self.lock(), u8::try_from(sys)) {
            peers.insert(sys, from);
            *last = Some(from);
        }
    }

    /// Open with `connect`, read until the connection fails, then open again after a back-off
    /// that doubles from 0.5 s to 5 s while opening keeps failing.
    fn reconnecting(
        &self,
        zero_is_end: bool,
        on_event: &OnEvent,
        connect: impl Fn() -> io::Result<(Box<dyn Read + Send>, Box<dyn Write + Send>, String)>,
    ) {
        let mut backoff = BACKOFF.0;
        let mut said_failing = false;
        loop {
            match connect() {
                Ok((mut reader, writer, peer)) => {
                    backoff = BACKOFF.0;
                    said_failing = false;
                    *self.lock() = Writer::Stream(writer);
                    on_event(LinkEvent::Up(peer));
                    let why = read_stream(&mut *reader, zero_is_end, on_event);
                    *self.lock() = Writer::None;
                    on_event(LinkEvent::Down(why));
                }
                Err(e) => {
                    if !said_failing {
                        said_failing = true;
                        on_event(LinkEvent::Down(format!("cannot open: {e}")));
                    }
                    backoff = (backoff * 2).min(BACKOFF.1);
                }
            }
            std::thread::sleep(backoff);
        }
    }
}

/// Read and frame `reader` until it ends or fails: why it did. A read of 0 bytes is the end
/// of a socket (`zero_is_end`), a serial read's timeout otherwise.
fn read_stream(reader: &mut dyn Read, zero_is_end: bool, on_event: &OnEvent) -> String {
    let mut decoder = Decoder::default();
    let mut buf = vec![0u8; 4096];
    let mut liveness = Liveness::new(true);
    loop {
        match reader.read(&mut buf) {
            Ok(0) if zero_is_end => return "closed by the peer".to_string(),
            Ok(0) => {}
            Ok(n) => {
                if liveness.data() {
                    on_event(LinkEvent::Up("data again".to_string()));
                }
                decoder.push(&buf[..n]);
                for d in decoder.drain(false) {
                    on_event(LinkEvent::Decoded(d));
                }
            }
            Err(e) if is_timeout(&e) || e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return e.to_string(),
        }
        liveness.check_silence(on_event);
    }
}

/// Whether a link's data is flowing: up from its first data until it fails or stays silent for
/// [`SILENCE`], up again at the next data.
struct Liveness {
    last_data: Instant,
    up: bool,
}

impl Liveness {
    fn new(up: bool) -> Liveness {
        Liveness {
            last_data: Instant::now(),
            up,
        }
    }

    /// Data arrived: whether the link was down until now (the caller says it is up).
    fn data(&mut self) -> bool {
        self.last_data = Instant::now();
        !std::mem::replace(&mut self.up, true)
    }

    /// The link failed: whether it was up until now (the caller says why it is down).
    fn down(&mut self) -> bool {
        std::mem::replace(&mut self.up, false)
    }

    /// Report the link down once it has been up and silent for longer than [`SILENCE`].
    fn check_silence(&mut self, on_event: &OnEvent) {
        if self.up && self.last_data.elapsed() > SILENCE {
            self.up = false;
            on_event(LinkEvent::Down(format!(
                "no data for {:.0} s",
                SILENCE.as_secs_f64()
            )));
        }
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
    )
}

fn resolve(addr: &str) -> io::Result<SocketAddr> {
    addr.to_socket_addrs()?.next().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::AddrNotAvailable,
            format!("{addr} resolves to no address"),
        )
    })
}

/// Serial devices as raw 8N1 byte streams through termios.
mod serial {
    use std::fs::{File, OpenOptions};
    use std::io;
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    use std::path::Path;

    /// The supported baud rates and their termios speeds.
    pub const BAUDS: [(u32, libc::speed_t); 10] = [
        (9600, libc::B9600),
        (19200, libc::B19200),
        (38400, libc::B38400),
        (57600, libc::B57600),
        (115_200, libc::B115200),
        (230_400, libc::B230400),
        (460_800, libc::B460800),
        (500_000, libc::B500000),
        (921_600, libc::B921600),
        (1_500_000, libc::B1500000),
    ];

    /// The termios speed of `baud`, if supported.
    pub fn speed(baud: u32) -> Option<libc::speed_t> {
        BAUDS.iter().find(|(b, _)| *b == baud).map(|(_, s)| *s)
    }

    /// Open `device` raw at `baud`; reads return 0 bytes after 0.2 s without data.
    pub fn open(device: &Path, baud: u32) -> io::Result<File> {
        let speed = speed(baud).ok_or_else(|| io::Error::other(format!("baud rate {baud}")))?;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY)
            .open(device)?;
        let fd = file.as_raw_fd();
        // SAFETY: `fd` is an open descriptor owned by `file` for the whole block, and `tio` is
        // a plain struct termios filled by tcgetattr before it is changed and written back.
        unsafe {
            let mut tio: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(fd, &mut tio) != 0 {
                return Err(io::Error::last_os_error());
            }
            libc::cfmakeraw(&mut tio);
            tio.c_cflag |= libc::CLOCAL | libc::CREAD;
            tio.c_cc[libc::VMIN] = 0;
            tio.c_cc[libc::VTIME] = 2;
            if libc::cfsetispeed(&mut tio, speed) != 0
                || libc::cfsetospeed(&mut tio, speed) != 0
                || libc::tcsetattr(fd, libc::TCSANOW, &tio) != 0
            {
                return Err(io::Error::last_os_error());
            }
        }
        Ok(file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn connect_strings_parse_and_bad_ones_name_the_forms() {
        assert_eq!(
            "udpin:0.0.0.0:14550".parse(),
            Ok(Endpoint::UdpIn("0.0.0.0:14550".into()))
        );
        assert_eq!(
            "tcp:127.0.0.1:5760".parse(),
            Ok(Endpoint::Tcp("127.0.0.1:5760".into()))
        );
        assert_eq!(
            "serial:/dev/ttyUSB0:57600".parse(),
            Ok(Endpoint::Serial {
                device: "/dev/ttyUSB0".into(),
                baud: 57600
            })
        );
        let e = "udp:1.2.3.4:5".parse::<Endpoint>().unwrap_err();
        assert!(e.contains(ENDPOINT_FORMS), "{e}");
        assert!("udpin:0.0.0.0:99999".parse::<Endpoint>().is_err());
        let e = "serial:/dev/ttyS0:12345".parse::<Endpoint>().unwrap_err();
        assert!(e.contains("57600"), "{e}");
    }

    fn heartbeat_frame(sys: u8) -> Vec<u8> {
        super::super::frame::encode(
            mavlink::MavHeader {
                system_id: u32::from(sys),
                component_id: 1,
                sequence: 0,
            },
            &super::super::frame::tests::heartbeat(),
        )
    }

    #[test]
    fn a_tcp_link_reconnects_after_the_peer_drops_it() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let (tx, rx) = mpsc::channel();
        let tx = Mutex::new(tx);
        let _link = Link::open(
            &Endpoint::Tcp(addr.to_string()),
            Box::new(move |e| {
                let _ = tx.lock().unwrap().send(e);
            }),
        )
        .unwrap();
        let wait = || rx.recv_timeout(Duration::from_secs(10)).unwrap();
        for round in 0..2 {
            let (mut peer, _) = listener.accept().unwrap();
            assert!(matches!(wait(), LinkEvent::Up(_)), "round {round}");
            peer.write_all(&heartbeat_frame(1)).unwrap();
            assert!(matches!(wait(), LinkEvent::Decoded(Decoded::Message(..))));
            drop(peer);
            assert!(matches!(wait(), LinkEvent::Down(_)), "round {round}");
        }
    }

    #[test]
    fn a_serial_device_is_read_raw() {
        // A pseudo-terminal stands in for the device.
        let (mut master, mut slave) = (0, 0);
        // SAFETY: openpty writes two descriptors into the two ints; no name, termios or size.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert_eq!(rc, 0);
        let path = std::fs::read_link(format!("/proc/self/fd/{slave}")).unwrap();
        let (tx, rx) = mpsc::channel();
        let tx = Mutex::new(tx);
        let link = Link::open(
            &Endpoint::Serial {
                device: path,
                baud: 57600,
            },
            Box::new(move |e| {
                let _ = tx.lock().unwrap().send(e);
            }),
        )
        .unwrap();
        assert!(matches!(
            rx.recv_timeout(Duration::from_secs(5)).unwrap(),
            LinkEvent::Up(_)
        ));
        // SAFETY: `master` is the open pty master; the buffer outlives the call.
        let mut master_file = unsafe {
            use std::os::unix::io::FromRawFd;
            std::fs::File::from_raw_fd(master)
        };
        master_file.write_all(&heartbeat_frame(3)).unwrap();
        let got = rx.recv_timeout(Duration::from_secs(5)).unwrap();
        assert!(
            matches!(&got, LinkEvent::Decoded(Decoded::Message(h, _)) if h.system_id == 3),
            "{got:?}"
        );
        link.send(Some(3), b"\xfe").unwrap();
        let mut byte = [0u8; 1];
        master_file.read_exact(&mut byte).unwrap();
        assert_eq!(byte, [0xFE]);
    }
}
