! brickfmt_stream: the streaming writer (brickfmt/stream.h) from Fortran, through
! iso_c_binding. Compile this file with your program (it is source, not a compiled module:
! .mod files belong to one compiler version) and link -lbrickfmt.
!
!   use brickfmt_stream
!   type(c_ptr) :: opt, s
!   type(brickfmt_volume) :: vol
!   vol = brickfmt_volume([256_c_int64_t, 256_c_int64_t, 256_c_int64_t], BRICKFMT_F32, 1, &
!                         [1d0, 1d0, 1d0], [0d0, 0d0, 0d0])
!   opt = brickfmt_stream_options_new()
!   rc = brickfmt_options_parse_f(opt, "codec=zstd:1;threads=1")
!   rc = brickfmt_open_f("out_%04d.brick", vol, opt, s)
!   if (rc /= BRICKFMT_OK) print *, brickfmt_last_error_f()
!   call brickfmt_stream_options_free(opt)
!   rc = brickfmt_stream_begin_step(s, step, time)
!   rc = brickfmt_stream_put_slab(s, z0, nz, field(:, :, k), nbytes, BRICKFMT_STREAM_COPY)
!   rc = brickfmt_stream_end_step(s)
!   rc = brickfmt_stream_close(s)
!
! The array is x fastest: a Fortran array field(nx, ny, nz) is exactly the volume's order,
! and field(:, :, k0:k1) a slab. Integers are 64-bit (c_int64_t) where the C side has
! uint64_t (values below 2**63). Every function returns a status (BRICKFMT_OK = 0).
module brickfmt_stream
  use, intrinsic :: iso_c_binding
  implicit none
  private

  integer(c_int), parameter, public :: BRICKFMT_OK = 0, BRICKFMT_INVALID_ARGUMENT = 1, BRICKFMT_IO_ERROR = 2, &
                                       BRICKFMT_CORRUPT = 3, BRICKFMT_UNSUPPORTED = 4, BRICKFMT_OUT_OF_MEMORY = 5, &
                                       BRICKFMT_CANCELLED = 6, BRICKFMT_INTERNAL = 7
  integer(c_int32_t), parameter, public :: BRICKFMT_U8 = 0, BRICKFMT_I8 = 1, BRICKFMT_U16 = 2, BRICKFMT_I16 = 3, &
                                           BRICKFMT_U32 = 4, BRICKFMT_I32 = 5, BRICKFMT_U64 = 6, BRICKFMT_I64 = 7, &
                                           BRICKFMT_F32 = 8, BRICKFMT_F64 = 9
  integer(c_int), parameter, public :: BRICKFMT_STREAM_COPY = 0, BRICKFMT_STREAM_BORROW = 1

  ! brickfmt_volume of stream.h, field for field (80 bytes).
  type, bind(c), public :: brickfmt_volume
    integer(c_int64_t) :: dims(3)
    integer(c_int32_t) :: type
    integer(c_int32_t) :: components
    real(c_double) :: spacing(3)
    real(c_double) :: origin(3)
  end type

  type, bind(c), public :: brickfmt_stream_stats
    integer(c_int64_t) :: steps_written, steps_failed, bytes_in, bytes_out, queue_bytes, queue_peak_bytes
    real(c_double) :: producer_wait_seconds, build_seconds
  end type

  public :: brickfmt_stream_options_new, brickfmt_stream_options_set, brickfmt_stream_options_parse, &
            brickfmt_stream_options_free, brickfmt_stream_check, brickfmt_stream_open, &
            brickfmt_stream_set_metadata, brickfmt_stream_begin_step, brickfmt_stream_begin_step_path, &
            brickfmt_stream_put_slab, brickfmt_stream_put_bytes, brickfmt_stream_put_block, &
            brickfmt_stream_end_step, brickfmt_stream_abandon_step, brickfmt_stream_wait, &
            brickfmt_stream_poll, brickfmt_stream_close, brickfmt_stream_get_stats, brickfmt_stream_last_error
  public :: brickfmt_options_parse_f, brickfmt_open_f, brickfmt_set_metadata_f, brickfmt_last_error_f

  interface
    function brickfmt_stream_options_new() bind(c) result(options)
      import :: c_ptr
      type(c_ptr) :: options
    end function
    function brickfmt_stream_options_set(options, key, value) bind(c) result(rc)
      import :: c_ptr, c_char, c_int
      type(c_ptr), value :: options
      character(kind=c_char), dimension(*), intent(in) :: key, value
      integer(c_int) :: rc
    end function
    function brickfmt_stream_options_parse(options, list) bind(c) result(rc)
      import :: c_ptr, c_char, c_int
      type(c_ptr), value :: options
      character(kind=c_char), dimension(*), intent(in) :: list
      integer(c_int) :: rc
    end function
    subroutine brickfmt_stream_options_free(options) bind(c)
      import :: c_ptr
      type(c_ptr), value :: options
    end subroutine
    function brickfmt_stream_check(pattern, volume, options) bind(c) result(rc)
      import :: c_ptr, c_char, c_int, brickfmt_volume
      character(kind=c_char), dimension(*), intent(in) :: pattern
      type(brickfmt_volume), intent(in) :: volume
      type(c_ptr), value :: options
      integer(c_int) :: rc
    end function
    function brickfmt_stream_open(pattern, volume, options, stream) bind(c) result(rc)
      import :: c_ptr, c_char, c_int, brickfmt_volume
      character(kind=c_char), dimension(*), intent(in) :: pattern
      type(brickfmt_volume), intent(in) :: volume
      type(c_ptr), value :: options
      type(c_ptr), intent(out) :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_set_metadata(stream, key, value) bind(c) result(rc)
      import :: c_ptr, c_char, c_int
      type(c_ptr), value :: stream
      character(kind=c_char), dimension(*), intent(in) :: key, value
      integer(c_int) :: rc
    end function
    function brickfmt_stream_begin_step(stream, step, time) bind(c) result(rc)
      import :: c_ptr, c_int, c_int64_t, c_double
      type(c_ptr), value :: stream
      integer(c_int64_t), value :: step
      real(c_double), value :: time
      integer(c_int) :: rc
    end function
    function brickfmt_stream_begin_step_path(stream, step, time, path) bind(c) result(rc)
      import :: c_ptr, c_int, c_int64_t, c_double, c_char
      type(c_ptr), value :: stream
      integer(c_int64_t), value :: step
      real(c_double), value :: time
      character(kind=c_char), dimension(*), intent(in) :: path
      integer(c_int) :: rc
    end function
    function brickfmt_stream_put_slab(stream, z0, nz, data, nbytes, flags) bind(c) result(rc)
      import :: c_ptr, c_int, c_int64_t
      type(c_ptr), value :: stream
      integer(c_int64_t), value :: z0, nz
      type(*), dimension(*), intent(in) :: data  ! assumed size and type: any array, by its address
      integer(c_int64_t), value :: nbytes
      integer(c_int), value :: flags
      integer(c_int) :: rc
    end function
    function brickfmt_stream_put_bytes(stream, data, nbytes, flags) bind(c) result(rc)
      import :: c_ptr, c_int, c_int64_t
      type(c_ptr), value :: stream
      type(*), dimension(*), intent(in) :: data
      integer(c_int64_t), value :: nbytes
      integer(c_int), value :: flags
      integer(c_int) :: rc
    end function
    function brickfmt_stream_put_block(stream, origin, extent, data, nbytes, flags) bind(c) result(rc)
      import :: c_ptr, c_int, c_int64_t
      type(c_ptr), value :: stream
      integer(c_int64_t), intent(in) :: origin(3), extent(3)
      type(*), dimension(*), intent(in) :: data
      integer(c_int64_t), value :: nbytes
      integer(c_int), value :: flags
      integer(c_int) :: rc
    end function
    function brickfmt_stream_end_step(stream) bind(c) result(rc)
      import :: c_ptr, c_int
      type(c_ptr), value :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_abandon_step(stream) bind(c) result(rc)
      import :: c_ptr, c_int
      type(c_ptr), value :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_wait(stream) bind(c) result(rc)
      import :: c_ptr, c_int
      type(c_ptr), value :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_poll(stream) bind(c) result(rc)
      import :: c_ptr, c_int
      type(c_ptr), value :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_close(stream) bind(c) result(rc)
      import :: c_ptr, c_int
      type(c_ptr), value :: stream
      integer(c_int) :: rc
    end function
    function brickfmt_stream_get_stats(stream, stats) bind(c) result(rc)
      import :: c_ptr, c_int, brickfmt_stream_stats
      type(c_ptr), value :: stream
      type(brickfmt_stream_stats), intent(out) :: stats
      integer(c_int) :: rc
    end function
    function brickfmt_stream_last_error() bind(c) result(message)
      import :: c_ptr
      type(c_ptr) :: message
    end function
    function c_strlen(s) bind(c, name="strlen") result(n)
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
      integer(c_size_t) :: n
    end function
  end interface

contains

  ! The same calls with Fortran strings (trailing blanks dropped, NUL added).
  function brickfmt_options_parse_f(options, list) result(rc)
    type(c_ptr), intent(in) :: options
    character(len=*), intent(in) :: list
    integer(c_int) :: rc
    rc = brickfmt_stream_options_parse(options, trim(list)//c_null_char)
  end function

  function brickfmt_open_f(pattern, volume, options, stream) result(rc)
    character(len=*), intent(in) :: pattern
    type(brickfmt_volume), intent(in) :: volume
    type(c_ptr), intent(in) :: options
    type(c_ptr), intent(out) :: stream
    integer(c_int) :: rc
    rc = brickfmt_stream_open(trim(pattern)//c_null_char, volume, options, stream)
  end function

  function brickfmt_set_metadata_f(stream, key, value) result(rc)
    type(c_ptr), intent(in) :: stream
    character(len=*), intent(in) :: key, value
    integer(c_int) :: rc
    rc = brickfmt_stream_set_metadata(stream, trim(key)//c_null_char, trim(value)//c_null_char)
  end function

  ! The calling thread's last message, as a Fortran string.
  function brickfmt_last_error_f() result(message)
    character(len=:), allocatable :: message
    type(c_ptr) :: p
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    p = brickfmt_stream_last_error()
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate (character(len=n) :: message)
    do i = 1, n
      message(i:i) = chars(i)
    end do
  end function

end module brickfmt_stream
