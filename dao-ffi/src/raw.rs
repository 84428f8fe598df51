//! The only `unsafe` of the library: C's pointers turned into Rust references after every check
//! that can be made (NULL, alignment, size, the context's tag), the context placed into the
//! caller's buffer, the C deadline callback called, and the C library's `abort()`.
//!
//! What cannot be checked is the caller's side of the contract, stated in `dao.h` and on each
//! function of [`crate::api`]: a pointer with a length points to that many valid elements; the
//! context buffer is the one given to `dao_init` and is used by one thread at a time; the
//! scenario bytes outlive their use by the context; the callback may be called with its `user`
//! pointer during `dao_plan`.

use core::ffi::c_void;
use core::marker::PhantomData;
use core::mem::{MaybeUninit, align_of, size_of};
use core::ptr::{NonNull, addr_of_mut};

use dao_core::optimize::Budget;

use dao_core::dynamics::State;

use crate::capacity::{DAO_MAX_VEHICLES, FfiControls, FfiLoaded, FfiMission, FfiSearch, FfiWorkspace};
use crate::context::{BadArgument, Context};
use crate::message::Message;
use crate::status::DaoStatus;

/// The C deadline callback: `bool (*should_stop)(void *user)`, NULL for none.
pub type DaoShouldStop = Option<unsafe extern "C" fn(user: *mut c_void) -> bool>;

/// Places an empty [`Context`] into `buf`, `len` bytes, after checking them.
///
/// # Safety
///
/// `buf` is NULL or points to `len` writable bytes that nothing else uses while the context
/// lives.
pub unsafe fn init(buf: *mut c_void, len: usize) -> DaoStatus {
    if buf.is_null() {
        return DaoStatus::NullPointer;
    }
    let p = buf.cast::<Context>();
    if len < size_of::<Context>() || !p.is_aligned() {
        return DaoStatus::BadBuffer;
    }
    // SAFETY: `p` is non-NULL, aligned for `Context` and points to at least
    // `size_of::<Context>()` writable bytes (the caller's promise and the checks above). Each
    // field is written in place, so that no context-sized value is built on the stack; the tag
    // is written last, after every other field holds a valid value, so a context is only ever
    // accepted (see `context_mut`) when it is whole.
    unsafe {
        addr_of_mut!((*p).tag).write(0);
        addr_of_mut!((*p).loaded).write(FfiLoaded::empty());
        addr_of_mut!((*p).has_scenario).write(false);
        addr_of_mut!((*p).initial).write(FfiControls::empty());
        addr_of_mut!((*p).input).write(FfiControls::empty());
        addr_of_mut!((*p).grad).write(FfiControls::empty());
        addr_of_mut!((*p).workspace).write(FfiWorkspace::new());
        addr_of_mut!((*p).search).write(FfiSearch::new());
        addr_of_mut!((*p).result).write(None);
        addr_of_mut!((*p).error).write(Message::new());
        addr_of_mut!((*p).mission).write(FfiMission::new());
        addr_of_mut!((*p).filter).write(None);
        addr_of_mut!((*p).states).write([State::zeros(); DAO_MAX_VEHICLES]);
        addr_of_mut!((*p).replanned).write(false);
        addr_of_mut!((*p).tag).write(Context::TAG);
    }
    DaoStatus::Ok
}

/// The context at `ctx`, mutably, after checking NULL, alignment and the tag, with its last
/// error cleared: every call that takes a context mutably starts afresh, so after a call that
/// succeeds `dao_last_error` reports nothing.
///
/// # Safety
///
/// `ctx` is NULL or the buffer given to `dao_init` (at least `dao_context_size()` readable and
/// writable bytes; initialised by it, or else its first 8 bytes are initialised memory), and no
/// other reference to it is live (one thread at a time).
pub unsafe fn context_mut<'a>(ctx: *mut Context) -> Result<&'a mut Context, DaoStatus> {
    if ctx.is_null() {
        return Err(DaoStatus::NullPointer);
    }
    if !ctx.is_aligned() {
        return Err(DaoStatus::BadBuffer);
    }
    // SAFETY: `ctx` is non-NULL and aligned, and its `tag` field is readable initialised memory
    // (the caller's promise).
    let tag = unsafe { addr_of_mut!((*ctx).tag).read() };
    if tag != Context::TAG {
        return Err(DaoStatus::NotInitialised);
    }
    // SAFETY: the tag is only written by `init`, after every field; so the context is a valid,
    // initialised `Context`, and the caller promises that nothing else references it.
    let ctx = unsafe { &mut *ctx };
    ctx.error.clear();
    Ok(ctx)
}

/// The context at `ctx`, shared, with the checks of [`context_mut`].
///
/// # Safety
///
/// As [`context_mut`], except that other shared uses may be live.
pub unsafe fn context_ref<'a>(ctx: *const Context) -> Result<&'a Context, DaoStatus> {
    if ctx.is_null() {
        return Err(DaoStatus::NullPointer);
    }
    if !ctx.is_aligned() {
        return Err(DaoStatus::BadBuffer);
    }
    // SAFETY: as in `context_mut`.
    let tag = unsafe { (&raw const (*ctx).tag).read() };
    if tag != Context::TAG {
        return Err(DaoStatus::NotInitialised);
    }
    // SAFETY: as in `context_mut`; only shared access is made.
    Ok(unsafe { &*ctx })
}

/// Checks a C array `p` of `len` elements: NULL is only allowed for `len == 0` (an empty
/// slice), the pointer must be aligned and the bytes must fit `isize::MAX`.
fn check_array<T>(p: *const T, len: usize) -> Result<bool, BadArgument> {
    if len == 0 {
        return Ok(false);
    }
    if p.is_null() {
        return Err(BadArgument::Null);
    }
    if !p.is_aligned() {
        return Err(BadArgument::Misaligned);
    }
    if len > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(BadArgument::TooLong);
    }
    Ok(true)
}

/// The C array `p`, `len` elements, as a slice.
///
/// # Safety
///
/// `p` is NULL or points to `len` initialised elements that nothing writes during `'a`.
pub unsafe fn slice<'a, T>(p: *const T, len: usize) -> Result<&'a [T], BadArgument> {
    if !check_array(p, len)? {
        return Ok(&[]);
    }
    // SAFETY: `p` is non-NULL, aligned, `len * size_of::<T>() <= isize::MAX` (checked), and
    // points to `len` initialised elements not written meanwhile (the caller's promise).
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// The C array `p`, `len` elements, as a mutable slice of possibly uninitialised elements (C
/// output arrays are often fresh `malloc` memory), which the library only writes.
///
/// # Safety
///
/// `p` is NULL or points to `len` writable elements that nothing else uses during `'a`.
pub unsafe fn slice_out<'a, T>(p: *mut T, len: usize) -> Result<&'a mut [MaybeUninit<T>], BadArgument> {
    if !check_array(p, len)? {
        return Ok(&mut []);
    }
    // SAFETY: as in `slice`, and nothing else uses the elements (the caller's promise);
    // `MaybeUninit<T>` has `T`'s layout and needs no initialised contents.
    Ok(unsafe { core::slice::from_raw_parts_mut(p.cast::<MaybeUninit<T>>(), len) })
}

/// The C array `p`, `len` initialised elements, as a mutable slice the library reads and writes
/// for as long as the caller lends it.
///
/// # Safety
///
/// `p` is NULL or points to `len` initialised, writable elements that nothing else reads or
/// writes during `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, len: usize) -> Result<&'a mut [T], BadArgument> {
    if !check_array(p, len)? {
        return Ok(&mut []);
    }
    // SAFETY: as in `slice`, the elements initialised, and nothing else uses them during `'a`
    // (the caller's promise).
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// A caller's place for one value of `T`, checked, that the library writes without reading it
/// (the memory may hold anything, for example an invalid enum value, so no reference to it is
/// made).
pub struct Out<'a, T> {
    p: NonNull<T>,
    _place: PhantomData<&'a mut T>,
}

impl<T> Out<'_, T> {
    /// Writes `value` into the caller's place.
    pub fn set(self, value: T) {
        // SAFETY: `p` is non-NULL, aligned and writable for `'a` with nothing else using it (the
        // promise of `out`); `write` neither reads nor drops the old contents.
        unsafe { self.p.as_ptr().write(value) }
    }
}

/// The caller's place `p` for one `T`, after checking NULL and alignment.
///
/// # Safety
///
/// `p` is NULL or points to a writable `T` that nothing else uses during `'a`.
pub unsafe fn out<'a, T>(p: *mut T) -> Result<Out<'a, T>, BadArgument> {
    let Some(p) = NonNull::new(p) else { return Err(BadArgument::Null) };
    if !p.as_ptr().is_aligned() {
        return Err(BadArgument::Misaligned);
    }
    Ok(Out { p, _place: PhantomData })
}

/// A copy of the caller's value at `p` (a `#[repr(C)]` struct of integers, for which every bit
/// pattern is valid), or `T::default()` for NULL.
///
/// # Safety
///
/// `p` is NULL or points to a readable, initialised `T`.
pub unsafe fn read_or_default<T: Copy + Default>(p: *const T) -> Result<T, BadArgument> {
    if p.is_null() {
        return Ok(T::default());
    }
    if !p.is_aligned() {
        return Err(BadArgument::Misaligned);
    }
    // SAFETY: non-NULL, aligned, readable and initialised (the caller's promise).
    Ok(unsafe { p.read() })
}

/// The caller's deadline callback as a dao-core [`Budget`].
pub struct Callback {
    should_stop: unsafe extern "C" fn(user: *mut c_void) -> bool,
    user: *mut c_void,
}

impl Callback {
    /// Wraps `should_stop` and its `user` pointer.
    ///
    /// # Safety
    ///
    /// `should_stop(user)` may be called, any number of times, while the returned value lives.
    pub unsafe fn new(should_stop: unsafe extern "C" fn(user: *mut c_void) -> bool, user: *mut c_void) -> Self {
        Self { should_stop, user }
    }
}

impl Budget for Callback {
    fn exhausted(&mut self) -> bool {
        // SAFETY: the promise of `Callback::new`.
        unsafe { (self.should_stop)(self.user) }
    }
}

/// Ends the program through the C library's `abort()` (the panic handler's last resort).
#[cfg(not(test))]
pub fn abort() -> ! {
    unsafe extern "C" {
        /// The C library's `abort`, which never returns.
        safe fn abort() -> !;
    }
    abort()
}

/// Alignment the context needs, for `dao_context_align`.
pub const fn context_align() -> usize {
    align_of::<Context>()
}

/// Bytes the context needs, for `dao_context_size`.
pub const fn context_size() -> usize {
    size_of::<Context>()
}
