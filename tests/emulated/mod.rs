//! Runs a command inside a Linux guest on an emulated processor with AVX-512, so that a test
//! can run fre's AVX-512 path on a machine whose processor lacks it.
//!
//! The emulator is Bochs (Debian's `bochs`), whose x86 model `corei7_skylake_x` has
//! AVX-512F/CD/BW/DQ/VL and which emulates those instructions (QEMU's TCG stops at AVX2;
//! valgrind does not decode AVX-512). The guest is a Debian kernel with an initramfs that holds
//! busybox, the binaries to run, the shared libraries `ldd` names for them, and an `/init` that
//! runs the command and powers off. Its console is the emulated serial port, written to a file
//! that is the guest's whole answer.
//!
//! `scripts/emulation/install.sh` installs the tools and puts the kernel at [`KERNEL`] (or
//! `FRE_EMULATION_KERNEL` names one). Emulation runs about two hundred times slower than the
//! host: a few minutes for the SIMD test.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Where `scripts/emulation/install.sh` puts the guest kernel.
pub const KERNEL: &str = "/usr/local/share/fre-emulation/vmlinuz";

/// The programs the guest is built and run with (Debian packages in brackets, all installed
/// by `scripts/emulation/install.sh`).
const TOOLS: [&str; 8] = [
    "bochs",    // [bochs, bochs-term] the emulator
    "syslinux", // [syslinux] the disk's boot loader
    "mcopy",    // [mtools] files onto the FAT disk, which needs no mount
    "mkfs.fat", // [dosfstools]
    "cpio",     // [cpio] the initramfs
    "gzip", "ldd",
    "strip", // [binutils] debug info off the binaries: a smaller initramfs, a faster boot
];
/// Bochs's firmware ([bochsbios], [vgabios]) and a busybox for the guest's shell.
const BIOS: &str = "/usr/share/bochs/BIOS-bochs-latest";
const VGA_BIOS: &str = "/usr/share/vgabios/vgabios.bin";
const BUSYBOX: &str = "/bin/busybox";

/// The disk's geometry: 64 cylinders of 16 heads of 63 sectors, 33 MB, room for the kernel
/// (8 MB) and the initramfs.
const CYLINDERS: u64 = 64;
const HEADS: u64 = 16;
const SECTORS: u64 = 63;

/// The kernel's command line. `clearcpuid=xsaves,xsavec`: Bochs 2.7 reports the size of the
/// compacted XSAVE area wrongly (CPUID leaf 0xD.1), so Linux 6.1 would find its XSAVE layout
/// inconsistent and turn XSAVE off, and AVX with it; without XSAVES and XSAVEC it uses the
/// standard layout, whose size Bochs reports right, and keeps AVX-512.
const KERNEL_ARGS: &str =
    "console=ttyS0,115200 quiet loglevel=3 mitigations=off nokaslr clearcpuid=xsaves,xsavec";

/// What the guest printed on its console, and how long it ran.
pub struct GuestRun {
    pub console: String,
    pub seconds: f64,
}

impl GuestRun {
    /// The exit status of the guest's command, as its `/init` reports it.
    pub fn exit_code(&self) -> Option<i32> {
        self.marked("guest-exit:")
            .and_then(|c| c.trim().parse().ok())
    }

    /// The guest processor's feature flags, as its kernel reports them.
    pub fn cpu_flags(&self) -> Vec<&str> {
        self.marked("guest-flags:")
            .map(|l| l.split_whitespace().collect())
            .unwrap_or_default()
    }

    fn marked(&self, marker: &str) -> Option<&str> {
        self.console
            .lines()
            .find_map(|l| l.trim_end_matches('\r').strip_prefix(marker))
    }
}

fn on_path(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The kernel to boot: `FRE_EMULATION_KERNEL`, else [`KERNEL`].
fn kernel() -> PathBuf {
    std::env::var_os("FRE_EMULATION_KERNEL")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(KERNEL))
}

/// What is missing to run a guest (a tool or file, named), if anything.
pub fn check() -> Result<(), String> {
    if let Some(tool) = TOOLS.iter().find(|t| !on_path(t)) {
        return Err(format!("the program {tool}"));
    }
    for file in [BIOS, VGA_BIOS, BUSYBOX] {
        if !Path::new(file).is_file() {
            return Err(file.into());
        }
    }
    let k = kernel();
    if !k.is_file() {
        return Err(format!("the kernel {}", k.display()));
    }
    Ok(())
}

fn run(cmd: &mut Command) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The shared libraries `binary` loads, as `ldd` resolves them on the host.
fn libraries(binary: &Path) -> Vec<PathBuf> {
    let out = Command::new("ldd").arg(binary).output().unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        // "libc.so.6 => /lib/x86_64-linux-gnu/libc.so.6 (0x…)" or "/lib64/ld-linux-x86-64.so.2 (0x…)"
        .filter_map(|l| {
            let path = l.split("=>").last()?.split_whitespace().next()?;
            path.starts_with('/').then(|| PathBuf::from(path))
        })
        .collect()
}

/// Copies `host` to `guest` under `root` (an absolute guest path), without debug info.
fn place(root: &Path, host: &Path, guest: &Path, strip: bool) {
    let dst = root.join(guest.strip_prefix("/").unwrap());
    std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
    if strip {
        run(Command::new("strip").arg("-o").arg(&dst).arg(host));
    } else {
        std::fs::copy(host, &dst).unwrap();
    }
}

/// Boots the guest with `binaries` (host path, guest path) in it and runs `command` (a shell
/// line, in `/`), then returns its console. `dir` is an empty folder for the disk,
/// the initramfs and the console file. Panics when the guest does not power off by `timeout`.
pub fn run_in_guest(
    dir: &Path,
    binaries: &[(PathBuf, PathBuf)],
    command: &str,
    timeout: Duration,
) -> GuestRun {
    let root = dir.join("root");
    for sub in ["proc", "sys", "dev", "tmp", "bin"] {
        std::fs::create_dir_all(root.join(sub)).unwrap();
    }
    let mut libs = libraries(Path::new(BUSYBOX));
    place(&root, Path::new(BUSYBOX), Path::new(BUSYBOX), false);
    for (host, guest) in binaries {
        // /tmp is the initramfs's own folder, writable and not a mount: a binary built under
        // the host's /tmp (a clone there) stays visible at its host path.
        assert!(
            !["/proc", "/sys", "/dev"]
                .iter()
                .any(|m| guest.starts_with(m)),
            "{}: a mount hides this guest path",
            guest.display()
        );
        place(&root, host, guest, true);
        libs.extend(libraries(host));
    }
    libs.sort();
    libs.dedup();
    for lib in &libs {
        place(&root, lib, lib, false);
    }
    let mut init = String::from(
        "#!/bin/busybox sh\n\
         /bin/busybox --install -s /bin\n\
         mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev\n\
         echo \"guest-flags: $(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2)\"\n",
    );
    // The console drains to the serial port after a write returns: the pause keeps the last
    // lines from being cut off by the power-off.
    writeln!(
        init,
        "cd / && {command}\necho \"guest-exit: $?\"\nsleep 1\npoweroff -f"
    )
    .unwrap();
    let init_path = root.join("init");
    std::fs::write(&init_path, init).unwrap();
    run(Command::new("chmod").arg("+x").arg(&init_path));

    let initrd = dir.join("initrd.gz");
    run(Command::new("sh").current_dir(&root).arg("-c").arg(format!(
        "find . | cpio -o -H newc --quiet | gzip -1 > '{}'",
        initrd.display()
    )));
    let disk = dir.join("disk.img");
    std::fs::File::create(&disk)
        .unwrap()
        .set_len(CYLINDERS * HEADS * SECTORS * 512)
        .unwrap();
    run(Command::new("mkfs.fat").args(["-F", "16"]).arg(&disk));
    run(Command::new("syslinux").arg("--install").arg(&disk));
    let cfg = dir.join("syslinux.cfg");
    std::fs::write(
        &cfg,
        format!(
            "DEFAULT linux\nPROMPT 0\nTIMEOUT 0\nLABEL linux\n  KERNEL vmlinuz\n  \
             APPEND initrd=initrd.gz {KERNEL_ARGS}\n"
        ),
    )
    .unwrap();
    for (file, name) in [
        (kernel(), "vmlinuz"),
        (initrd, "initrd.gz"),
        (cfg, "syslinux.cfg"),
    ] {
        run(Command::new("mcopy")
            .arg("-i")
            .arg(&disk)
            .arg(&file)
            .arg(format!("::{name}")));
    }

    let console = dir.join("console.txt");
    let rc = dir.join("bochsrc");
    // ips only scales the guest's clock (its timings mean nothing); rfb with timeout=0 is a
    // display that waits for no viewer; Debian's build has the debugger, which `-rc` tells to
    // continue at once.
    std::fs::write(
        &rc,
        format!(
            "megs: 1024\n\
             cpu: model=corei7_skylake_x, count=1, ips=200000000\n\
             romimage: file={BIOS}\n\
             vgaromimage: file={VGA_BIOS}\n\
             ata0-master: type=disk, path={disk}, mode=flat, cylinders={CYLINDERS}, heads={HEADS}, spt={SECTORS}\n\
             boot: disk\n\
             com1: enabled=1, mode=file, dev={console}\n\
             display_library: rfb, options=\"timeout=0\"\n\
             sound: driver=dummy\n\
             speaker: enabled=0\n\
             log: {log}\n\
             clock: sync=none, time0=local\n\
             panic: action=fatal\n\
             error: action=report\n\
             info: action=ignore\n",
            disk = disk.display(),
            console = console.display(),
            log = dir.join("bochs.log").display(),
        ),
    )
    .unwrap();
    let debugger = dir.join("debugger.rc");
    std::fs::write(&debugger, "c\n").unwrap();

    let start = Instant::now();
    let mut bochs = Command::new("bochs")
        .arg("-q")
        .arg("-rc")
        .arg(&debugger)
        .arg("-f")
        .arg(&rc)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(dir.join("bochs.out")).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("bochs starts");
    // The guest powers off when its command is done, which ends Bochs (with a status that says
    // nothing of the command: the console does).
    while bochs.try_wait().unwrap().is_none() {
        if start.elapsed() > timeout {
            let _ = bochs.kill();
            let _ = bochs.wait();
            let text = std::fs::read_to_string(&console).unwrap_or_default();
            let skip = text.chars().count().saturating_sub(3000);
            let tail: String = text.chars().skip(skip).collect();
            panic!("the guest did not power off within {timeout:?}; its console ends:\n{tail}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    GuestRun {
        console: std::fs::read_to_string(&console).unwrap_or_default(),
        seconds: start.elapsed().as_secs_f64(),
    }
}
