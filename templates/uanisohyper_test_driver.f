C     Test driver for uanisohyper_inv: reads lines of 9 invariants from
C     standard input until end of file and prints, per line,
C     U, UI1(1..9) and UI2(1..45) (one value per line, ES format).
      program uaniso_driver
      implicit real*8 (a-h, o-z)
      character *80 cmname
      dimension aInv(9), ua(2), zeta(1), ui1(9), ui2(45), ui3(45)
      dimension statev(1), fieldv(1), fieldvInc(1), props(1)
      integer k
      cmname = 'AF'
      zeta(1) = 0.5d0
   10 read (*, *, end=20) (aInv(k), k = 1, 9)
      call uanisohyper_inv(aInv, ua, zeta, 2, 9, ui1, ui2, ui3,
     *     37.d0, 1, cmname, 1, 1, 0, statev, 0, fieldv, fieldvInc,
     *     0, props)
      write (*, '(ES24.16)') ua(1)
      write (*, '(ES24.16)') (ui1(k), k = 1, 9)
      write (*, '(ES24.16)') (ui2(k), k = 1, 45)
      goto 10
   20 continue
      end
