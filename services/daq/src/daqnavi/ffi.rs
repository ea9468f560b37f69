//! Advantech DAQNavi (`libbiodaq.so`), loaded at run time. Its ANSI-C interface (`bdaqctrl.h`
//! with `_BDAQ_C_INTERFACE`, DAQNavi 4) exports one symbol, `AdxDaqNaviLibInitialize`, which
//! returns the library's function tables; the header's `InstantAiCtrl_*` functions are inline
//! calls through them. This module binds only the entries the backend uses, by their table index
//! and with the header's exact C types. Every `unsafe` of the daqnavi backend is in this file.

use std::ffi::c_void;
use std::rc::Rc;

use libloading::Library;

pub use crate::board::LoadError;

/// `ErrorCode` (a C enum whose values go up to 0xE000FFFF).
pub type ErrorCode = u32;
pub const SUCCESS: ErrorCode = 0;
/// `Scenario`.
pub const SCE_INSTANT_AI: i32 = 1 << 0;
pub const SCE_INSTANT_AO: i32 = 1 << 3;
/// `AccessMode::ModeWrite`.
pub const MODE_WRITE: i32 = 1;
/// `MAX_DEVICE_DESC_LEN`.
pub const MAX_DEVICE_DESC_LEN: usize = 64;

/// `DeviceInformation` (wchar_t is 32 bit on Linux).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct DeviceInformation {
    pub device_number: i32,
    pub device_mode: i32,
    pub module_index: i32,
    pub description: [libc::wchar_t; MAX_DEVICE_DESC_LEN],
}

/// `DaqNaviLib`: version and the function tables (`DAQ_FN const *`).
#[repr(C)]
#[derive(Debug)]
pub struct DaqNaviLib {
    pub version: i32,
    pub revision: i32,
    pub global: *const *const c_void,
    pub base: *const *const c_void,
    pub ai: *const *const c_void,
    pub ao: *const *const c_void,
    pub dio: *const *const c_void,
    pub cntr: *const *const c_void,
}

/// The table entries used, `(table, index)` as in bdaqctrl.h.
pub mod index {
    pub const GBL_ENUM_TO_STRING: usize = 3;
    pub const BASE_ARRAY_GET_LENGTH: usize = 1;
    pub const BASE_ARRAY_GET_ITEM: usize = 2;
    pub const BASE_DISPOSE: usize = 84;
    pub const BASE_SET_SELECTED_DEVICE: usize = 86;
    pub const BASE_CREATE: usize = 91;
    pub const AI_CHANNEL_SET_VALUE_RANGE: usize = 8;
    pub const AI_FEATURES_GET_RESOLUTION: usize = 22;
    pub const AI_GET_FEATURES: usize = 58;
    pub const AI_GET_CHANNELS: usize = 59;
    pub const AI_GET_CHANNEL_COUNT: usize = 60;
    pub const AI_READ_ANY: usize = 61;
    pub const AO_CHANNEL_SET_VALUE_RANGE: usize = 2;
    pub const AO_FEATURES_GET_RESOLUTION: usize = 5;
    pub const AO_GET_FEATURES: usize = 25;
    pub const AO_GET_CHANNELS: usize = 26;
    pub const AO_GET_CHANNEL_COUNT: usize = 27;
    pub const AO_WRITE_ANY: usize = 32;
}

type InitializeFn = unsafe extern "C" fn() -> *const DaqNaviLib;
type EnumToStringFn = unsafe extern "C" fn(*const libc::wchar_t, i32, i32, *mut libc::wchar_t) -> ErrorCode;
type CreateFn = unsafe extern "C" fn(i32) -> *mut c_void;
type DisposeFn = unsafe extern "C" fn(*mut c_void);
type SelectFn = unsafe extern "C" fn(*mut c_void, *const DeviceInformation) -> ErrorCode;
type GetPtrFn = unsafe extern "C" fn(*mut c_void) -> *mut c_void;
type GetI32Fn = unsafe extern "C" fn(*mut c_void) -> i32;
type GetItemFn = unsafe extern "C" fn(*mut c_void, i32) -> *mut c_void;
type SetRangeFn = unsafe extern "C" fn(*mut c_void, i32) -> ErrorCode;
type AnyFn = unsafe extern "C" fn(*mut c_void, i32, i32, *mut c_void, *mut f64) -> ErrorCode;


/// The loaded library and its tables (valid while `_lib` lives, which is as long as this).
pub struct DaqNavi {
    tables: *const DaqNaviLib,
    _lib: Library,
}

impl std::fmt::Debug for DaqNavi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("DaqNavi")
    }
}

/// An instant AI or AO control (`InstantAiCtrl *` / `InstantAoCtrl *`), disposed on drop.
#[derive(Debug)]
pub struct Ctrl {
    lib: Rc<DaqNavi>,
    obj: *mut c_void,
    ai: bool,
}

/// The header's wide strings (wchar_t, NUL-terminated).
pub fn to_wide(s: &str) -> Vec<libc::wchar_t> {
    s.chars().map(|c| c as libc::wchar_t).chain(std::iter::once(0)).collect()
}

impl DaqNavi {
    pub fn load(library: &str) -> Result<DaqNavi, LoadError> {
        // SAFETY: loading libbiodaq runs its initialisers; nothing else is done.
        let lib = unsafe { Library::new(library) }.map_err(|e| LoadError::Library(e.to_string()))?;
        // SAFETY: AdxDaqNaviLibInitialize is `DaqNaviLib const * AdxDaqNaviLibInitialize()`.
        let init: InitializeFn = unsafe { *lib.get::<InitializeFn>(b"AdxDaqNaviLibInitialize\0").map_err(|e| LoadError::Symbol("AdxDaqNaviLibInitialize", e.to_string()))? };
        // SAFETY: a call without arguments; the result is checked for null below.
        let tables = unsafe { init() };
        if tables.is_null() {
            return Err(LoadError::Symbol("AdxDaqNaviLibInitialize", "it returned no function tables".into()));
        }
        Ok(DaqNavi { tables, _lib: lib })
    }

    /// Entry `i` of a table, cast to its C type `F`.
    ///
    /// # Safety
    /// `F` must be the entry's exact function type in bdaqctrl.h.
    unsafe fn entry<F: Copy>(&self, table: fn(&DaqNaviLib) -> *const *const c_void, i: usize) -> F {
        // SAFETY: `tables` came from AdxDaqNaviLibInitialize and stays valid while the library
        // is loaded; the tables are at least as long as the header's highest index used here.
        unsafe {
            let p = *table(&*self.tables).add(i);
            std::mem::transmute_copy::<*const c_void, F>(&p)
        }
    }

    /// DAQNavi's name of an error code (`AdxEnumToString("ErrorCode", ...)`).
    pub fn error_text(&self, code: ErrorCode) -> String {
        let name = to_wide("ErrorCode");
        let mut buf = [0 as libc::wchar_t; 128];
        // SAFETY: Global[3] is `ErrorCode (wchar_t const *, int32, int32, wchar_t *)`; both
        // buffers are valid for the given lengths.
        let rc = unsafe { self.entry::<EnumToStringFn>(|t| t.global, index::GBL_ENUM_TO_STRING)(name.as_ptr(), code as i32, buf.len() as i32, buf.as_mut_ptr()) };
        let text: String = buf.iter().take_while(|c| **c != 0).filter_map(|c| char::from_u32(*c as u32)).collect();
        if rc == SUCCESS && !text.is_empty() {
            format!("{text} (0x{code:08X})")
        } else {
            format!("DAQNavi error 0x{code:08X}")
        }
    }

    /// `InstantAiCtrl_Create` / `InstantAoCtrl_Create` (via `DaqCtrlBase_Create`).
    pub fn create(self: &Rc<Self>, ai: bool) -> Option<Ctrl> {
        // SAFETY: Base[91] is `DaqCtrlBase * (Scenario)`.
        let obj = unsafe { self.entry::<CreateFn>(|t| t.base, index::BASE_CREATE)(if ai { SCE_INSTANT_AI } else { SCE_INSTANT_AO }) };
        (!obj.is_null()).then(|| Ctrl { lib: Rc::clone(self), obj, ai })
    }
}

fn check(lib: &DaqNavi, rc: ErrorCode) -> Result<(), String> {
    // Warnings (0xA...) are not failures.
    if rc == SUCCESS || rc & 0xF000_0000 != 0xE000_0000 {
        Ok(())
    } else {
        Err(lib.error_text(rc))
    }
}

impl Ctrl {
    /// `Instant{Ai,Ao}Ctrl_setSelectedDevice` by description, ModeWrite.
    pub fn select_device(&self, description: &str) -> Result<(), String> {
        let mut info = DeviceInformation { device_number: -1, device_mode: MODE_WRITE, module_index: 0, description: [0; MAX_DEVICE_DESC_LEN] };
        for (d, c) in info.description.iter_mut().zip(to_wide(description)).take(MAX_DEVICE_DESC_LEN - 1) {
            *d = c;
        }
        // SAFETY: Base[86] is `ErrorCode (void *, DeviceInformation const *)`; `info` outlives the call.
        check(&self.lib, unsafe { self.lib.entry::<SelectFn>(|t| t.base, index::BASE_SET_SELECTED_DEVICE)(self.obj, &info) })
    }

    pub fn channel_count(&self) -> i32 {
        let i = if self.ai { index::AI_GET_CHANNEL_COUNT } else { index::AO_GET_CHANNEL_COUNT };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: Ai[60] / Ao[27] are `int32 (void *)`.
        unsafe { self.lib.entry::<GetI32Fn>(table, i)(self.obj) }
    }

    /// The converter resolution, bits (`AiFeatures_getResolution` / `AoFeatures_getResolution`).
    pub fn resolution_bits(&self) -> i32 {
        let (features, resolution) = if self.ai { (index::AI_GET_FEATURES, index::AI_FEATURES_GET_RESOLUTION) } else { (index::AO_GET_FEATURES, index::AO_FEATURES_GET_RESOLUTION) };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: Ai[58] / Ao[25] are `AiFeatures * (void *)` / `AoFeatures * (void *)`; Ai[22] /
        // Ao[5] are `int32 (void *)` on that object.
        unsafe {
            let f = self.lib.entry::<GetPtrFn>(table, features)(self.obj);
            if f.is_null() {
                return 0;
            }
            self.lib.entry::<GetI32Fn>(table, resolution)(f)
        }
    }

    /// `AiChannel_setValueRange` / `AoChannel_setValueRange` on channel `channel` of `getChannels`.
    pub fn set_value_range(&self, channel: i32, value_range: i32) -> Result<(), String> {
        let (get_channels, set_range) = if self.ai { (index::AI_GET_CHANNELS, index::AI_CHANNEL_SET_VALUE_RANGE) } else { (index::AO_GET_CHANNELS, index::AO_CHANNEL_SET_VALUE_RANGE) };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: getChannels is `IArray * (void *)`; Base[1] `int32 (IArray *)`; Base[2]
        // `void * (IArray *, int32)`, called with an index below the length; setValueRange is
        // `ErrorCode (void *, ValueRange)` on that channel object.
        unsafe {
            let channels = self.lib.entry::<GetPtrFn>(table, get_channels)(self.obj);
            if channels.is_null() {
                return Err("the control has no channel collection".into());
            }
            let n = self.lib.entry::<GetI32Fn>(|t| t.base, index::BASE_ARRAY_GET_LENGTH)(channels);
            if channel < 0 || channel >= n {
                return Err(format!("the device has channels 0 to {}", n - 1));
            }
            let item = self.lib.entry::<GetItemFn>(|t| t.base, index::BASE_ARRAY_GET_ITEM)(channels, channel);
            check(&self.lib, self.lib.entry::<SetRangeFn>(table, set_range)(item, value_range))
        }
    }

    /// `InstantAiCtrl_ReadAny` of one channel, scaled (V).
    pub fn read_scaled(&self, channel: i32) -> Result<f64, String> {
        let mut v = f64::NAN;
        // SAFETY: Ai[61] is `ErrorCode (void *, int32, int32, void *, double *)`; a null raw
        // buffer asks for scaled data only, into one valid double.
        check(&self.lib, unsafe { self.lib.entry::<AnyFn>(|t| t.ai, index::AI_READ_ANY)(self.obj, channel, 1, std::ptr::null_mut(), &mut v) })?;
        Ok(v)
    }

    /// `InstantAoCtrl_WriteAny` of one channel, scaled (V).
    pub fn write_scaled(&self, channel: i32, volts: f64) -> Result<(), String> {
        let mut v = volts;
        // SAFETY: Ao[32] is `ErrorCode (void *, int32, int32, void *, double *)`; one valid double.
        check(&self.lib, unsafe { self.lib.entry::<AnyFn>(|t| t.ao, index::AO_WRITE_ANY)(self.obj, channel, 1, std::ptr::null_mut(), &mut v) })
    }
}

impl Drop for Ctrl {
    fn drop(&mut self) {
        // SAFETY: Base[84] is `void (void *)`; the control is disposed exactly once, here.
        unsafe { self.lib.entry::<DisposeFn>(|t| t.base, index::BASE_DISPOSE)(self.obj) }
    }
}
