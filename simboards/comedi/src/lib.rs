//! A simulated Advantech PCI-1711 behind comedilib's C interface (`include/comedilib.h`).
//!
//! Built as `libpneuservo_sim_comedi.so`, it exports the subset of libcomedi the DAQ bridge's
//! `comedi` backend loads, with the C declarations of `pneuservo_board_ffi::comedi`, and answers as the `adv_pci1710` driver does
//! for a PCI-1711: subdevice 0 analog input (16 channels, 12 bit, ±10/±5/±2.5/±1.25/±0.625 V),
//! subdevice 1 analog output (2 channels, 12 bit, 0-5/0-10 V), then digital I/O and a counter.
//! Behind it is one [`SimRig`] per open device; its config and faults come from
//! `PNEUSERVO_SIM_BOARD` (see `pneuservo_simrig::config`).

use std::ffi::{c_char, c_int, c_uint, c_void, CStr};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Mutex;

use pneuservo_simrig::{from_code, to_code, SimBoardSetup, SimRig};

use pneuservo_board_ffi::comedi::{
    self as ffi, cr_chan_range, ComediInsn, ComediInsnlist, ComediRange, LsamplT, INSN_READ, INSN_WRITE, SUBD_AI, SUBD_AO, SUBD_COUNTER, SUBD_DI,
    SUBD_DO, UNIT_VOLT,
};

// Every export has the signature the DAQ bridge calls it through.
const _: ffi::OpenFn = comedi_open;
const _: ffi::CloseFn = comedi_close;
const _: ffi::ErrnoFn = comedi_errno;
const _: ffi::StrerrorFn = comedi_strerror;
const _: ffi::FindSubdeviceFn = comedi_find_subdevice_by_type;
const _: ffi::NChannelsFn = comedi_get_n_channels;
const _: ffi::NRangesFn = comedi_get_n_ranges;
const _: ffi::MaxdataFn = comedi_get_maxdata;
const _: ffi::RangeFn = comedi_get_range;
const _: ffi::DataReadFn = comedi_data_read;
const _: ffi::DataWriteFn = comedi_data_write;
const _: ffi::InsnlistFn = comedi_do_insnlist;

const MAXDATA: LsamplT = 0x0fff;

const fn volts(min: f64, max: f64) -> ComediRange {
    ComediRange { min, max, unit: UNIT_VOLT }
}

static AI_RANGES: [ComediRange; 5] = [volts(-10.0, 10.0), volts(-5.0, 5.0), volts(-2.5, 2.5), volts(-1.25, 1.25), volts(-0.625, 0.625)];
static AO_RANGES: [ComediRange; 2] = [volts(0.0, 5.0), volts(0.0, 10.0)];
/// (type, channels) per subdevice, as adv_pci1710 lays out a PCI-1711.
const SUBDEVICES: [(c_int, c_uint); 5] = [(SUBD_AI, 16), (SUBD_AO, 2), (SUBD_DI, 16), (SUBD_DO, 16), (SUBD_COUNTER, 1)];

/// The device the board answers to when its config names none.
pub const DEFAULT_DEVICE: &str = "/dev/comedi0";

static ERRNO: AtomicI32 = AtomicI32::new(0);
static RIG: Mutex<Option<SimRig>> = Mutex::new(None);
/// What `comedi_open` hands out: only its address matters.
static HANDLE: u8 = 0;

fn fail(errno: c_int) -> c_int {
    ERRNO.store(errno, Ordering::SeqCst);
    -1
}

fn ranges(subdevice: c_uint) -> Option<&'static [ComediRange]> {
    match SUBDEVICES.get(subdevice as usize)?.0 {
        SUBD_AI => Some(&AI_RANGES),
        SUBD_AO => Some(&AO_RANGES),
        _ => None,
    }
}

fn valid_channel(subdevice: c_uint, channel: c_uint) -> bool {
    SUBDEVICES.get(subdevice as usize).is_some_and(|(_, n)| channel < *n)
}

fn with_rig<T>(it: *mut c_void, f: impl FnOnce(&mut SimRig) -> Result<T, c_int>) -> Result<T, c_int> {
    if it.cast_const() != (&raw const HANDLE).cast::<c_void>() {
        return Err(libc::EBADF);
    }
    let mut guard = RIG.lock().map_err(|_| libc::EIO)?;
    let rig = guard.as_mut().ok_or(libc::EBADF)?;
    f(rig)
}

/// `comedi_t *comedi_open(const char *filename);`
///
/// # Safety
/// `filename` must be a valid NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn comedi_open(filename: *const c_char) -> *mut c_void {
    if filename.is_null() {
        fail(libc::EINVAL);
        return std::ptr::null_mut();
    }
    // SAFETY: the caller passes a NUL-terminated string.
    let name = unsafe { CStr::from_ptr(filename) }.to_string_lossy().into_owned();
    let setup = match SimBoardSetup::from_env() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            fail(libc::EINVAL);
            return std::ptr::null_mut();
        }
    };
    if name != setup.device.as_deref().unwrap_or(DEFAULT_DEVICE) {
        fail(libc::ENOENT);
        return std::ptr::null_mut();
    }
    match RIG.lock() {
        Ok(mut rig) => {
            *rig = Some(SimRig::new(&setup));
            (&raw const HANDLE).cast::<c_void>().cast_mut()
        }
        Err(_) => {
            fail(libc::EIO);
            std::ptr::null_mut()
        }
    }
}

/// `int comedi_close(comedi_t *it);`
#[no_mangle]
pub extern "C" fn comedi_close(it: *mut c_void) -> c_int {
    match with_rig(it, |_| Ok(())) {
        Ok(()) => {
            if let Ok(mut rig) = RIG.lock() {
                *rig = None;
            }
            0
        }
        Err(e) => fail(e),
    }
}

/// `int comedi_errno(void);`
#[no_mangle]
pub extern "C" fn comedi_errno() -> c_int {
    ERRNO.load(Ordering::SeqCst)
}

/// `const char *comedi_strerror(int errnum);` (errno values: the C library's text, as comedilib).
#[no_mangle]
pub extern "C" fn comedi_strerror(errnum: c_int) -> *const c_char {
    // SAFETY: strerror returns a pointer to a static or thread-local string.
    unsafe { libc::strerror(errnum) }
}

/// `int comedi_find_subdevice_by_type(comedi_t *it, int type, unsigned int start_subdevice);`
#[no_mangle]
pub extern "C" fn comedi_find_subdevice_by_type(it: *mut c_void, kind: c_int, start_subdevice: c_uint) -> c_int {
    let found = with_rig(it, |rig| {
        rig.check_present().map_err(|e| e.errno())?;
        let start = start_subdevice as usize;
        SUBDEVICES.iter().enumerate().skip(start).find(|(_, (t, _))| *t == kind).map(|(i, _)| i as c_int).ok_or(libc::ENODEV)
    });
    found.unwrap_or_else(fail)
}

/// `int comedi_get_n_channels(comedi_t *it, unsigned int subdevice);`
#[no_mangle]
pub extern "C" fn comedi_get_n_channels(it: *mut c_void, subdevice: c_uint) -> c_int {
    with_rig(it, |_| SUBDEVICES.get(subdevice as usize).map(|(_, n)| *n as c_int).ok_or(libc::EINVAL)).unwrap_or_else(fail)
}

/// `int comedi_get_n_ranges(comedi_t *it, unsigned int subdevice, unsigned int chan);`
#[no_mangle]
pub extern "C" fn comedi_get_n_ranges(it: *mut c_void, subdevice: c_uint, chan: c_uint) -> c_int {
    with_rig(it, |_| {
        if !valid_channel(subdevice, chan) {
            return Err(libc::EINVAL);
        }
        ranges(subdevice).map(|r| r.len() as c_int).ok_or(libc::EINVAL)
    })
    .unwrap_or_else(fail)
}

/// `lsampl_t comedi_get_maxdata(comedi_t *it, unsigned int subdevice, unsigned int chan);` (0 on error)
#[no_mangle]
pub extern "C" fn comedi_get_maxdata(it: *mut c_void, subdevice: c_uint, chan: c_uint) -> LsamplT {
    match with_rig(it, |_| if valid_channel(subdevice, chan) && ranges(subdevice).is_some() { Ok(MAXDATA) } else { Err(libc::EINVAL) }) {
        Ok(m) => m,
        Err(e) => {
            fail(e);
            0
        }
    }
}

/// `comedi_range *comedi_get_range(comedi_t *it, unsigned int subdevice, unsigned int chan, unsigned int range);`
#[no_mangle]
pub extern "C" fn comedi_get_range(it: *mut c_void, subdevice: c_uint, chan: c_uint, range: c_uint) -> *mut ComediRange {
    let found = with_rig(it, |_| {
        if !valid_channel(subdevice, chan) {
            return Err(libc::EINVAL);
        }
        ranges(subdevice).and_then(|r| r.get(range as usize)).ok_or(libc::EINVAL)
    });
    match found {
        // comedilib hands out a non-const pointer into its own tables; callers only read it.
        Ok(r) => (r as *const ComediRange).cast_mut(),
        Err(e) => {
            fail(e);
            std::ptr::null_mut()
        }
    }
}

/// `int comedi_data_read(comedi_t *it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref, lsampl_t *data);`
///
/// # Safety
/// `data` must point to a writable `lsampl_t`.
#[no_mangle]
pub unsafe extern "C" fn comedi_data_read(it: *mut c_void, subd: c_uint, chan: c_uint, range: c_uint, _aref: c_uint, data: *mut LsamplT) -> c_int {
    let code = with_rig(it, |rig| {
        let r = match (SUBDEVICES.get(subd as usize), ranges(subd).and_then(|r| r.get(range as usize))) {
            (Some((SUBD_AI, n)), Some(r)) if chan < *n => r,
            _ => return Err(libc::EINVAL),
        };
        let v = rig.read_input_v(chan).map_err(|e| e.errno())?;
        Ok(to_code(v, r.min, r.max, MAXDATA))
    });
    match code {
        Ok(c) if !data.is_null() => {
            // SAFETY: the caller passes a writable lsampl_t.
            unsafe { *data = c };
            1
        }
        Ok(_) => fail(libc::EFAULT),
        Err(e) => fail(e),
    }
}

/// `int comedi_data_write(comedi_t *it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref, lsampl_t data);`
#[no_mangle]
pub extern "C" fn comedi_data_write(it: *mut c_void, subd: c_uint, chan: c_uint, range: c_uint, _aref: c_uint, data: LsamplT) -> c_int {
    let done = with_rig(it, |rig| {
        let r = match (SUBDEVICES.get(subd as usize), ranges(subd).and_then(|r| r.get(range as usize))) {
            (Some((SUBD_AO, n)), Some(r)) if chan < *n => r,
            _ => return Err(libc::EINVAL),
        };
        rig.write_output_v(chan, from_code(data, r.min, r.max, MAXDATA)).map_err(|e| e.errno())
    });
    match done {
        Ok(()) => 1,
        Err(e) => fail(e),
    }
}

/// One INSN_READ or INSN_WRITE of a list, on the locked rig.
fn do_insn(rig: &mut SimRig, insn: &ComediInsn) -> Result<(), c_int> {
    let (chan, range) = cr_chan_range(insn.chanspec);
    let kind = match insn.insn {
        INSN_READ => SUBD_AI,
        INSN_WRITE => SUBD_AO,
        _ => return Err(libc::EINVAL),
    };
    let r = match (SUBDEVICES.get(insn.subdev as usize), ranges(insn.subdev).and_then(|r| r.get(range as usize))) {
        (Some((t, n)), Some(r)) if *t == kind && chan < *n => r,
        _ => return Err(libc::EINVAL),
    };
    if insn.data.is_null() && insn.n > 0 {
        return Err(libc::EFAULT);
    }
    for i in 0..insn.n as usize {
        // SAFETY: `data` holds `n` lsampl_t (the caller's contract, as comedilib's).
        let slot = unsafe { &mut *insn.data.add(i) };
        if kind == SUBD_AI {
            *slot = to_code(rig.read_input_v(chan).map_err(|e| e.errno())?, r.min, r.max, MAXDATA);
        } else {
            rig.write_output_v(chan, from_code(*slot, r.min, r.max, MAXDATA)).map_err(|e| e.errno())?;
        }
    }
    Ok(())
}

/// `int comedi_do_insnlist(comedi_t *it, comedi_insnlist *il);` (INSN_READ and INSN_WRITE):
/// the number of instructions done.
///
/// # Safety
/// `il` must point to a valid list whose instructions point at their `n` samples.
#[no_mangle]
pub unsafe extern "C" fn comedi_do_insnlist(it: *mut c_void, il: *mut ComediInsnlist) -> c_int {
    if il.is_null() {
        return fail(libc::EFAULT);
    }
    // SAFETY: a valid list (the caller's contract).
    let list = unsafe { &*il };
    let done = with_rig(it, |rig| {
        for i in 0..list.n_insns as usize {
            // SAFETY: `insns` holds `n_insns` instructions.
            do_insn(rig, unsafe { &*list.insns.add(i) })?;
        }
        Ok(list.n_insns as c_int)
    });
    done.unwrap_or_else(fail)
}
