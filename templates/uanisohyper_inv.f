C ======================================================================
C  UANISOHYPER_INV for the L4L5 annulus fibrosus (kdfem, SPEC table 3.2)
C  Written by kdfem next to the deck; constants filled by the writer:
C    C10 = @C10@, C20 = @C20@, C30 = @C30@ (MPa)
C    a3 = @A3@ (MPa), b3 = @B3@, D1 = @D1@ (1/MPa, 0 = incompressible)
C  W = C10(I1-3) + C20(I1-3)**2 + C30(I1-3)**3
C    + a3/b3 (exp(b3(I4-1)**2) - 1) + a3/b3 (exp(b3(I6-1)**2) - 1)
C    + (J-1)**2/D1 (only when D1 > 0)
C  Fibre terms act in tension only (I4, I6 > 1).
C  Invariant order (ABAQUS, nFibers = 2, nInv = 9):
C    aInv = [I1b, I2b, J, I4(11), I5(11), I4(12), I5(12),
C            I4(22), I5(22)]
C  so I4 = aInv(4) and I6 = aInv(8). PROPS (PROPERTIES=6) override the
C  filled constants: C10, C20, C30, a3, b3, D1.
C ======================================================================
      subroutine uanisohyper_inv (aInv, ua, zeta, nFibers, nInv,
     *     ui1, ui2, ui3, temp, noel, cmname, incmpFlag, ihybFlag,
     *     numStatev, statev, numFieldv, fieldv, fieldvInc,
     *     numProps, props)
C
      include 'aba_param.inc'
C
      character *80 cmname
      dimension aInv(nInv), ua(2), zeta(nFibers*(nFibers-1)/2)
      dimension ui1(nInv), ui2(nInv*(nInv+1)/2), ui3(nInv*(nInv+1)/2)
      dimension statev(numStatev), fieldv(numFieldv)
      dimension fieldvInc(numFieldv), props(numProps)
      dimension cst(6)
      integer indx, i, j, k, n
C
      cst(1) = @C10F@
      cst(2) = @C20F@
      cst(3) = @C30F@
      cst(4) = @A3F@
      cst(5) = @B3F@
      cst(6) = @D1F@
      do k = 1, min(numProps, 6)
         cst(k) = props(k)
      end do
C
      do k = 1, nInv
         ui1(k) = 0.d0
      end do
      do k = 1, nInv*(nInv+1)/2
         ui2(k) = 0.d0
         ui3(k) = 0.d0
      end do
C
C     Yeoh matrix on the first invariant
      x = aInv(1) - 3.d0
      ua(1) = cst(1)*x + cst(2)*x*x + cst(3)*x*x*x
      ui1(1) = cst(1) + 2.d0*cst(2)*x + 3.d0*cst(3)*x*x
      ui2(indx(1,1)) = 2.d0*cst(2) + 6.d0*cst(3)*x
C
C     Fibre families: Ibar4(alpha,alpha), alpha = 1..nFibers
      do k = 1, nFibers
         n = 4 + k*(k-1) + 2*(k-1)
         s = aInv(n) - 1.d0
         if (s .gt. 0.d0) then
            e = exp(cst(5)*s*s)
            ua(1) = ua(1) + cst(4)/cst(5)*(e - 1.d0)
            ui1(n) = ui1(n) + 2.d0*cst(4)*s*e
            ui2(indx(n,n)) = ui2(indx(n,n))
     *           + 2.d0*cst(4)*e*(1.d0 + 2.d0*cst(5)*s*s)
         end if
      end do
C
C     Volumetric part (ignored by ABAQUS when TYPE=INCOMPRESSIBLE)
      if (cst(6) .gt. 0.d0) then
         dj = aInv(3) - 1.d0
         ua(1) = ua(1) + dj*dj/cst(6)
         ui1(3) = ui1(3) + 2.d0*dj/cst(6)
         ui2(indx(3,3)) = ui2(indx(3,3)) + 2.d0/cst(6)
      end if
C     No Mullins effect: the deviatoric energy is not needed
      ua(2) = ua(1)
      return
      end
C
C     Packed upper-triangle index of (i, j), ABAQUS convention
      integer function indx(i, j)
      integer i, j, ii, jj
      ii = min(i, j)
      jj = max(i, j)
      indx = ii + jj*(jj-1)/2
      return
      end
