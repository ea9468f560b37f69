//! A simulated Advantech USB-4711A behind DAQNavi's ANSI-C interface (`bdaqctrl.h`, DAQNavi 4).
//!
//! Built as `libpneuservo_sim_daqnavi.so`, it exports `AdxDaqNaviLibInitialize`, the one symbol
//! of `libbiodaq.so`, whose function tables carry, at the indices and with the C types of
//! `pneuservo_board_ffi::daqnavi` (the declarations the bridge loads them by),
//! the entries the DAQ bridge's `daqnavi` backend calls: instant AI (16 channels, 12 bit,
//! ±10/±5/±2.5/±1.25/±0.625 V) and instant AO (2 channels, 12 bit, 0-5/0-10 V) on the device
//! `USB-4711A,BID#0`. Any other entry aborts with its table and index. Behind it is one
//! [`SimRig`]; its config and faults come from `PNEUSERVO_SIM_BOARD`.

use std::ffi::c_void;
use std::sync::{Mutex, OnceLock};

use pneuservo_simrig::{from_code, to_code, RigError, SimBoardSetup, SimRig};

use pneuservo_board_ffi::daqnavi::{
    self as ffi, index, to_wide, DaqNaviLib, DeviceInformation, ErrorCode, ERROR_DEVICE_IO_TIME_OUT, ERROR_DEVICE_NOT_EXIST, ERROR_DEVICE_NOT_OPENED,
    ERROR_HANDLE_NOT_VALID, ERROR_PARAM_OUT_OF_RANGE, ERROR_PROP_VALUE_NOT_SPTED, SCE_INSTANT_AI, SCE_INSTANT_AO, SUCCESS,
};

const ERROR_NAMES: [(ErrorCode, &str); 7] = [
    (ERROR_HANDLE_NOT_VALID, "ErrorHandleNotValid"),
    (ERROR_PARAM_OUT_OF_RANGE, "ErrorParamOutOfRange"),
    (ERROR_PROP_VALUE_NOT_SPTED, "ErrorPropValueNotSpted"),
    (ERROR_DEVICE_NOT_OPENED, "ErrorDeviceNotOpened"),
    (ERROR_DEVICE_NOT_EXIST, "ErrorDeviceNotExist"),
    (ERROR_DEVICE_IO_TIME_OUT, "ErrorDeviceIoTimeOut"),
    (SUCCESS, "Success"),
];
const MAXDATA: u32 = 0x0fff;
const RESOLUTION_BITS: i32 = 12;
/// The device it answers to when its config names none.
pub const DEFAULT_DEVICE: &str = "USB-4711A,BID#0";

/// `ValueRange` values the card offers, with their limits (V).
const AI_RANGES: [(i32, f64, f64); 5] = [(1, -10.0, 10.0), (2, -5.0, 5.0), (3, -2.5, 2.5), (4, -1.25, 1.25), (12, -0.625, 0.625)];
const AO_RANGES: [(i32, f64, f64); 2] = [(8, 0.0, 5.0), (7, 0.0, 10.0)];

struct Tables {
    lib: DaqNaviLib,
    _entries: [Vec<*const c_void>; 6],
}
// SAFETY: the tables are built once and only read afterwards; they hold function addresses.
unsafe impl Send for Tables {}
// SAFETY: as above.
unsafe impl Sync for Tables {}

/// A channel object (`AiChannel *` / `AoChannel *`).
struct ChannelObj {
    range: (f64, f64),
}

/// `IArray *` of channels.
struct ArrayObj {
    items: Vec<*mut c_void>,
}

/// `AiFeatures *` / `AoFeatures *`.
struct FeaturesObj {
    resolution_bits: i32,
}

/// `InstantAiCtrl *` / `InstantAoCtrl *`.
struct CtrlObj {
    ai: bool,
    selected: bool,
    // Boxed: each channel's address is handed out and must never move.
    #[allow(clippy::vec_box)]
    channels: Vec<Box<ChannelObj>>,
    array: Box<ArrayObj>,
    features: Box<FeaturesObj>,
}

/// The rig and how many controls have it selected.
static RIG: Mutex<(Option<SimRig>, u32)> = Mutex::new((None, 0));

fn rig_error(e: RigError) -> ErrorCode {
    match e {
        RigError::Vanished => ERROR_DEVICE_NOT_EXIST,
        RigError::ReadFailed => ERROR_DEVICE_IO_TIME_OUT,
    }
}

fn with_rig<T>(f: impl FnOnce(&mut SimRig) -> Result<T, ErrorCode>) -> Result<T, ErrorCode> {
    let mut guard = RIG.lock().map_err(|_| ERROR_DEVICE_IO_TIME_OUT)?;
    f(guard.0.as_mut().ok_or(ERROR_DEVICE_NOT_OPENED)?)
}

/// # Safety
/// `obj` must be a control handed out by [`create`] and not yet disposed.
unsafe fn ctrl<'a>(obj: *mut c_void) -> &'a mut CtrlObj {
    // SAFETY: per the contract, a live CtrlObj of ours.
    unsafe { &mut *obj.cast::<CtrlObj>() }
}

extern "C" fn create(scenario: i32) -> *mut c_void {
    let ai = match scenario {
        SCE_INSTANT_AI => true,
        SCE_INSTANT_AO => false,
        _ => return std::ptr::null_mut(),
    };
    let (n, range) = if ai { (16, (-10.0, 10.0)) } else { (2, (0.0, 5.0)) };
    let mut channels: Vec<Box<ChannelObj>> = (0..n).map(|_| Box::new(ChannelObj { range })).collect();
    let items = channels.iter_mut().map(|c| (&mut **c as *mut ChannelObj).cast::<c_void>()).collect();
    let obj = CtrlObj { ai, selected: false, channels, array: Box::new(ArrayObj { items }), features: Box::new(FeaturesObj { resolution_bits: RESOLUTION_BITS }) };
    Box::into_raw(Box::new(obj)).cast()
}

unsafe extern "C" fn dispose(obj: *mut c_void) {
    if obj.is_null() {
        return;
    }
    // SAFETY: a control of ours, disposed once (the caller's contract).
    let c = unsafe { Box::from_raw(obj.cast::<CtrlObj>()) };
    if c.selected {
        if let Ok(mut rig) = RIG.lock() {
            rig.1 = rig.1.saturating_sub(1);
            if rig.1 == 0 {
                rig.0 = None;
            }
        }
    }
}

unsafe extern "C" fn set_selected_device(obj: *mut c_void, info: *const DeviceInformation) -> ErrorCode {
    if obj.is_null() || info.is_null() {
        return ERROR_HANDLE_NOT_VALID;
    }
    // SAFETY: a live control and a valid DeviceInformation (the caller's contract).
    let (c, info) = unsafe { (ctrl(obj), &*info) };
    let wanted: String = info.description.iter().take_while(|w| **w != 0).filter_map(|w| char::from_u32(*w as u32)).collect();
    let setup = match SimBoardSetup::from_env() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ERROR_DEVICE_NOT_EXIST;
        }
    };
    if wanted != setup.device.as_deref().unwrap_or(DEFAULT_DEVICE) {
        return ERROR_DEVICE_NOT_EXIST;
    }
    let Ok(mut rig) = RIG.lock() else { return ERROR_DEVICE_IO_TIME_OUT };
    if rig.0.is_none() {
        rig.0 = Some(SimRig::new(&setup));
    }
    if !c.selected {
        rig.1 += 1;
        c.selected = true;
    }
    SUCCESS
}

unsafe extern "C" fn get_channels(obj: *mut c_void) -> *mut c_void {
    // SAFETY: a live control (the caller's contract).
    let c = unsafe { ctrl(obj) };
    (&mut *c.array as *mut ArrayObj).cast()
}

unsafe extern "C" fn get_channel_count(obj: *mut c_void) -> i32 {
    // SAFETY: a live control.
    unsafe { ctrl(obj) }.channels.len() as i32
}

unsafe extern "C" fn get_features(obj: *mut c_void) -> *mut c_void {
    // SAFETY: a live control.
    let c = unsafe { ctrl(obj) };
    (&mut *c.features as *mut FeaturesObj).cast()
}

unsafe extern "C" fn features_get_resolution(f: *mut c_void) -> i32 {
    // SAFETY: a features object of a live control.
    unsafe { &*f.cast::<FeaturesObj>() }.resolution_bits
}

unsafe extern "C" fn array_get_length(a: *mut c_void) -> i32 {
    // SAFETY: an array of a live control.
    unsafe { &*a.cast::<ArrayObj>() }.items.len() as i32
}

unsafe extern "C" fn array_get_item(a: *mut c_void, i: i32) -> *mut c_void {
    // SAFETY: an array of a live control.
    let items = &unsafe { &*a.cast::<ArrayObj>() }.items;
    usize::try_from(i).ok().and_then(|i| items.get(i).copied()).unwrap_or(std::ptr::null_mut())
}

fn set_range(ch: *mut c_void, value_range: i32, table: &[(i32, f64, f64)]) -> ErrorCode {
    if ch.is_null() {
        return ERROR_HANDLE_NOT_VALID;
    }
    match table.iter().find(|(v, _, _)| *v == value_range) {
        Some(&(_, lo, hi)) => {
            // SAFETY: a channel object of a live control.
            unsafe { &mut *ch.cast::<ChannelObj>() }.range = (lo, hi);
            SUCCESS
        }
        None => ERROR_PROP_VALUE_NOT_SPTED,
    }
}

unsafe extern "C" fn ai_channel_set_value_range(ch: *mut c_void, value_range: i32) -> ErrorCode {
    set_range(ch, value_range, &AI_RANGES)
}

unsafe extern "C" fn ao_channel_set_value_range(ch: *mut c_void, value_range: i32) -> ErrorCode {
    set_range(ch, value_range, &AO_RANGES)
}

unsafe extern "C" fn read_any(obj: *mut c_void, start: i32, count: i32, _raw: *mut c_void, scaled: *mut f64) -> ErrorCode {
    // SAFETY: a live control.
    let c = unsafe { ctrl(obj) };
    if !c.ai || !c.selected {
        return ERROR_DEVICE_NOT_OPENED;
    }
    let (Ok(start), Ok(count)) = (usize::try_from(start), usize::try_from(count)) else { return ERROR_PARAM_OUT_OF_RANGE };
    if start + count > c.channels.len() || scaled.is_null() {
        return ERROR_PARAM_OUT_OF_RANGE;
    }
    for i in 0..count {
        let (lo, hi) = c.channels[start + i].range;
        match with_rig(|rig| rig.read_input_v((start + i) as u32).map_err(rig_error)) {
            // SAFETY: `scaled` holds `count` doubles (the caller's contract).
            Ok(v) => unsafe { *scaled.add(i) = from_code(to_code(v, lo, hi, MAXDATA), lo, hi, MAXDATA) },
            Err(e) => return e,
        }
    }
    SUCCESS
}

unsafe extern "C" fn write_any(obj: *mut c_void, start: i32, count: i32, _raw: *mut c_void, scaled: *mut f64) -> ErrorCode {
    // SAFETY: a live control.
    let c = unsafe { ctrl(obj) };
    if c.ai || !c.selected {
        return ERROR_DEVICE_NOT_OPENED;
    }
    let (Ok(start), Ok(count)) = (usize::try_from(start), usize::try_from(count)) else { return ERROR_PARAM_OUT_OF_RANGE };
    if start + count > c.channels.len() || scaled.is_null() {
        return ERROR_PARAM_OUT_OF_RANGE;
    }
    for i in 0..count {
        let (lo, hi) = c.channels[start + i].range;
        // SAFETY: `scaled` holds `count` doubles.
        let v = unsafe { *scaled.add(i) };
        if let Err(e) = with_rig(|rig| rig.write_output_v((start + i) as u32, from_code(to_code(v, lo, hi, MAXDATA), lo, hi, MAXDATA)).map_err(rig_error)) {
            return e;
        }
    }
    SUCCESS
}

unsafe extern "C" fn enum_to_string(name: *const libc::wchar_t, value: i32, len: i32, buf: *mut libc::wchar_t) -> ErrorCode {
    if name.is_null() || buf.is_null() || len <= 0 {
        return ERROR_PARAM_OUT_OF_RANGE;
    }
    let Some((_, text)) = ERROR_NAMES.iter().find(|(c, _)| *c == value as u32) else { return ERROR_PARAM_OUT_OF_RANGE };
    let wide = to_wide(text);
    if wide.len() > len as usize {
        return ERROR_PARAM_OUT_OF_RANGE;
    }
    // SAFETY: `buf` holds `len` wchar_t (the caller's contract), and wide.len() <= len.
    unsafe { std::ptr::copy_nonoverlapping(wide.as_ptr(), buf, wide.len()) };
    SUCCESS
}

/// Every entry this board does not offer: calling one is a bug of the caller, so say which.
extern "C" fn unsupported() {
    eprintln!("pneuservo-sim-daqnavi: an unsupported DAQNavi function was called");
    std::process::abort();
}

fn table(len: usize, entries: &[(usize, *const c_void)]) -> Vec<*const c_void> {
    let mut t = vec![unsupported as *const c_void; len];
    for (i, f) in entries {
        t[*i] = *f;
    }
    t
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        // Each entry through its declared C type: a function of another signature does not compile.
        let global = table(8, &[(index::GBL_ENUM_TO_STRING, enum_to_string as ffi::EnumToStringFn as *const c_void)]);
        let base = table(
            110,
            &[
                (index::BASE_ARRAY_GET_LENGTH, array_get_length as ffi::GetI32Fn as *const c_void),
                (index::BASE_ARRAY_GET_ITEM, array_get_item as ffi::GetItemFn as *const c_void),
                (index::BASE_DISPOSE, dispose as ffi::DisposeFn as *const c_void),
                (index::BASE_SET_SELECTED_DEVICE, set_selected_device as ffi::SelectFn as *const c_void),
                (index::BASE_CREATE, create as ffi::CreateFn as *const c_void),
            ],
        );
        let ai = table(
            120,
            &[
                (index::AI_CHANNEL_SET_VALUE_RANGE, ai_channel_set_value_range as ffi::SetRangeFn as *const c_void),
                (index::AI_FEATURES_GET_RESOLUTION, features_get_resolution as ffi::GetI32Fn as *const c_void),
                (index::AI_GET_FEATURES, get_features as ffi::GetPtrFn as *const c_void),
                (index::AI_GET_CHANNELS, get_channels as ffi::GetPtrFn as *const c_void),
                (index::AI_GET_CHANNEL_COUNT, get_channel_count as ffi::GetI32Fn as *const c_void),
                (index::AI_READ_ANY, read_any as ffi::AnyFn as *const c_void),
            ],
        );
        let ao = table(
            40,
            &[
                (index::AO_CHANNEL_SET_VALUE_RANGE, ao_channel_set_value_range as ffi::SetRangeFn as *const c_void),
                (index::AO_FEATURES_GET_RESOLUTION, features_get_resolution as ffi::GetI32Fn as *const c_void),
                (index::AO_GET_FEATURES, get_features as ffi::GetPtrFn as *const c_void),
                (index::AO_GET_CHANNELS, get_channels as ffi::GetPtrFn as *const c_void),
                (index::AO_GET_CHANNEL_COUNT, get_channel_count as ffi::GetI32Fn as *const c_void),
                (index::AO_WRITE_ANY, write_any as ffi::AnyFn as *const c_void),
            ],
        );
        let (dio, cntr) = (table(1, &[]), table(1, &[]));
        let lib = DaqNaviLib {
            version: 0x400,
            revision: 0,
            global: global.as_ptr(),
            base: base.as_ptr(),
            ai: ai.as_ptr(),
            ao: ao.as_ptr(),
            dio: dio.as_ptr(),
            cntr: cntr.as_ptr(),
        };
        Tables { lib, _entries: [global, base, ai, ao, dio, cntr] }
    })
}

/// `DaqNaviLib const * AdxDaqNaviLibInitialize();`
#[no_mangle]
pub extern "C" fn AdxDaqNaviLibInitialize() -> *const DaqNaviLib {
    const _: ffi::InitializeFn = AdxDaqNaviLibInitialize;
    &tables().lib
}
