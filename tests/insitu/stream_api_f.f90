! The C API from Fortran, through brickfmt_stream.f90: a float64 field per step, put one
! z slice at a time, and also written as a raw dump with Fortran stream I/O, so that
! insitu_test.sh can compare each step's file with brick-convert of its dump.
!   stream_api_f DIR NX NY NZ STEPS OPTIONS
! Writes DIR/f_%04d.brick (+ DIR/f.series.json) and DIR/fraw_%04d.raw. Exit 0, or 1.
program stream_api_f
  use, intrinsic :: iso_c_binding
  use brickfmt_stream
  implicit none
  character(len=4096) :: dir, arg, options, raw
  integer :: nx, ny, nz, steps, t, k, i, j, unit
  integer(c_int) :: rc
  type(c_ptr) :: opt, s
  type(brickfmt_volume) :: vol
  type(brickfmt_stream_stats) :: stats
  real(c_double), allocatable :: field(:, :, :)

  call get_command_argument(1, dir)
  call get_command_argument(2, arg); read (arg, *) nx
  call get_command_argument(3, arg); read (arg, *) ny
  call get_command_argument(4, arg); read (arg, *) nz
  call get_command_argument(5, arg); read (arg, *) steps
  call get_command_argument(6, options)
  allocate (field(nx, ny, nz))

  vol = brickfmt_volume([int(nx, c_int64_t), int(ny, c_int64_t), int(nz, c_int64_t)], BRICKFMT_F64, 1, &
                        [0.5d0, 0.5d0, 2d0], [0d0, 0d0, 0d0])  ! brick-convert has no --origin
  opt = brickfmt_stream_options_new()
  call check(brickfmt_options_parse_f(opt, options), "options")
  call check(brickfmt_open_f(trim(dir)//"/f_%04d.brick", vol, opt, s), "open")
  call brickfmt_stream_options_free(opt)
  do t = 0, steps - 1
    do k = 1, nz
      do j = 1, ny
        do i = 1, nx
          field(i, j, k) = sin(0.3d0 * i + t) * cos(0.2d0 * j) + 1d-3 * k * t
        end do
      end do
    end do
    field(1, 1, 1) = huge(1d0)  ! an extreme the spec defines: stays exact in level 0
    write (raw, '(a, "/fraw_", i4.4, ".raw")') trim(dir), t
    open (newunit=unit, file=raw, access="stream", form="unformatted", status="replace")
    write (unit) field
    close (unit)
    call check(brickfmt_stream_begin_step(s, int(t, c_int64_t), 1.5d0 * t), "begin_step")
    do k = 1, nz
      call check(brickfmt_stream_put_slab(s, int(k - 1, c_int64_t), 1_c_int64_t, field(:, :, k), &
                                          int(8 * nx * ny, c_int64_t), BRICKFMT_STREAM_BORROW), "put_slab")
    end do
    call check(brickfmt_stream_end_step(s), "end_step")
  end do
  ! A block that is not a whole-plane slab is refused clearly (reserved for MPI ranks).
  rc = brickfmt_stream_put_block(s, [0_c_int64_t, 0_c_int64_t, 0_c_int64_t], &
                                 [1_c_int64_t, int(ny, c_int64_t), 1_c_int64_t], field, 8_c_int64_t * ny, &
                                 BRICKFMT_STREAM_COPY)
  if (rc /= BRICKFMT_UNSUPPORTED) then
    print *, "stream_api_f: put_block of a partial plane gave", rc
    stop 1
  end if
  call check(brickfmt_stream_wait(s), "wait")
  call check(brickfmt_stream_get_stats(s, stats), "stats")
  call check(brickfmt_stream_close(s), "close")
  if (stats%steps_written /= steps .or. stats%bytes_in /= 8_c_int64_t * nx * ny * nz * steps) then
    print *, "stream_api_f: stats say", stats%steps_written, "steps and", stats%bytes_in, "bytes"
    stop 1
  end if

contains

  subroutine check(code, what)
    integer(c_int), intent(in) :: code
    character(len=*), intent(in) :: what
    if (code /= BRICKFMT_OK) then
      print *, "stream_api_f: ", what, ": status ", code, ": ", brickfmt_last_error_f()
      stop 1
    end if
  end subroutine

end program
