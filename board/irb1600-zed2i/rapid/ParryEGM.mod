MODULE ParryEGM
    !=====================================================================================
    ! parry: RAPID side of the EGM joint-streaming link for the IRB 1600 + shield cell.
    !
    ! What it does:
    !   1. moves to the home configuration (a fine point: EGM must start and end in one,
    !      and the first motion after a controller restart must be an ordinary RAPID move),
    !   2. sets up EGM in joint mode on the UDP Unicast device "PARRYD" (SIO-parry.cfg),
    !      using the External Motion Interface Data instance "PARRY" (MOC-parry.cfg),
    !   3. runs EGM joint sessions in a loop: parryd (on the RT box) streams the joint
    !      setpoints of every throw and always returns to home; a session ends when the
    !      convergence condition has held for CondTime (robot idle at home), and the next
    !      one starts at once, so a new throw can follow,
    !   4. stops cleanly when parryRun is set to FALSE (FlexPendant: Program Data, or RWS):
    !      the current session finishes, EGM is reset, the robot stays at home.
    !
    ! parryd is the UDP server, the controller is the client: the controller sends an
    ! EgmRobot every 4 ms (4.032 ms on a real IRC5) and parryd answers each one with one
    ! EgmSensor (planned.joints, DEGREES, relative to the axis calibration positions).
    !
    ! Every value marked SITE: must be checked on the real cell before the first run.
    ! Where our reference (EGM application manual as restated in the project's egm.md)
    ! is unsure, the comment says so. See README.md next to this file.
    !=====================================================================================

    ! --- names that must match the system parameters ------------------------------------
    ! UDP Unicast Device (topic Communication), see SIO-parry.cfg.
    CONST string PARRY_UC_DEVICE := "PARRYD";
    ! External Motion Interface Data instance (topic Motion), see MOC-parry.cfg.
    ! "PARRY" = conservative commissioning profile; "PARRY_FAST" = low-latency profile.
    CONST string PARRY_EXT_CONFIG := "PARRY";

    ! --- home configuration -------------------------------------------------------------
    ! SITE: must equal board/irb1600-zed2i/cell.toml robot.home, converted from radians to
    ! degrees: home = [0.0, -0.10, 0.35, 0.0, -0.25, 0.0] rad
    !            -> [0, -5.7296, 20.0535, 0, -14.3239, 0] deg.
    ! SITE: check once that the URDF joint zero and sign equal the controller's axis
    ! calibration position and direction on every axis (jog to home and compare the
    ! FlexPendant's joint display with the cell's home); our reference does not state it
    ! for the IRB 1600 URDF.
    CONST jointtarget jtParryHome := [[0, -5.7296, 20.0535, 0, -14.3239, 0], [9E9, 9E9, 9E9, 9E9, 9E9, 9E9]];
    ! A session may only start from home: every joint within this many degrees of it.
    CONST num HOME_TOL_DEG := 0.5;

    ! --- tool: the shield --------------------------------------------------------------
    ! SITE: shield plate + adapter, measured (cell.toml shield.mass = 1.0 kg, offset 0.01 m).
    ! The centre of gravity and the inertia here are placeholders: measure or use LoadIdentify.
    PERS tooldata tParryShield := [TRUE, [[0, 0, 10], [1, 0, 0, 0]], [1.0, [0, 0, 5], [1, 0, 0, 0], 0, 0, 0]];

    ! --- EGM parameters (our choices, see README.md "Parameters") ------------------------
    ! Convergence band of every joint, degrees (EGMActJoint \J1..\J6). Only used to decide
    ! when an idle session ends; the manual's default is +-0.5 deg, we keep it.
    CONST egm_minmax egmParryBand := [-0.5, 0.5];
    ! Low-pass bandwidth (Hz) on the sensor contribution (EGMActJoint \LpFilter). The system
    ! default is 20 Hz. Our setpoints are already smooth (jerk-limited B-splines), so the
    ! filter mostly adds lag; 20 Hz is kept for commissioning. Raise it step by step (50, then
    ! up to 100 Hz, the rpiRobotics low-latency profile) while watching for vibration; the
    ! manual warns that too low or too high values give unpredictable movement.
    ! \LpFilter overrides the bandwidth of the MOC instance: with PARRY_FAST set it to 100 too.
    CONST num EGM_LP_FILTER_HZ := 20;
    ! Cycle in ms, multiple of 4. parryd expects 4 ms (one reply per EgmRobot).
    CONST num EGM_SAMPLE_RATE_MS := 4;
    ! Max joint deviation from the start point (deg, one value for all joints). The default
    ! is 1000 deg; 200 deg still covers the widest planned excursion we expect from home
    ! (SITE: check against the table's trajectories) and stops grossly wrong references.
    CONST num EGM_MAX_POS_DEV_DEG := 200;
    ! Max admitted joint speed change (deg/s). The default 1 deg/s is far too restrictive
    ! (EGM would scale every interception down). 500 deg/s is above the IRB 1600-6/1.2's
    ! fastest axis (J6, 450 deg/s), so EGM never slows a legal trajectory; parryd enforces
    ! the cell's joint velocity limits itself. Our reference is vague on the exact semantics
    ! of this limit: confirm on the robot.
    CONST num EGM_MAX_SPEED_DEV_DEGS := 500;
    ! Communication timeout (s, EGMSetupUC \CommTimeout) -> ERR_UDPUC_COMM. The default is not
    ! stated in the manual (users report 1 s). 0.1 s = 25 cycles: a dead parryd is noticed
    ! quickly. The smallest value the controller accepts is not documented: if it refuses
    ! 0.1, use the smallest value it takes.
    CONST num EGM_COMM_TIMEOUT_S := 0.1;
    ! How long convergence must hold before EGMRunJoint returns (s). The session then ends
    ! and a new one is started, leaving a short gap in which a throw cannot be answered; a
    ! long CondTime makes those gaps rare. Any upper limit is not documented.
    CONST num EGM_COND_TIME_S := 600;
    ! Ramp-in time (s) from the start position to full tracking. The robot starts at home and
    ! parryd sends home, so a short ramp is enough (the manual's examples use 0.05 s).
    CONST num EGM_RAMP_IN_S := 0.05;
    ! Position correction gain 0..1: 1 = position control (default). 0 would be pure velocity
    ! control, which keeps moving with the last speed reference until CommTimeout.
    CONST num EGM_POS_CORR_GAIN := 1;

    ! --- run control --------------------------------------------------------------------
    ! Set to FALSE to stop after the current session (FlexPendant Program Data, or RWS).
    PERS bool parryRun := TRUE;
    ! Sessions run since start and communication timeouts seen (for the operator).
    VAR num parrySessions := 0;
    VAR num parryCommErrors := 0;

    VAR egmident egmParryId;

    PROC main()
        parryRun := TRUE;
        ! 1. an ordinary move to a fine point at home, slowly
        MoveAbsJ jtParryHome, v200, fine, tParryShield;
        ! 2. set up EGM once. EGMGetId/EGMSetupUC stay OUT of the loop: users report lost
        !    connections when EGMGetId/EGMReset run inside it (abb_libegm #54).
        EGMGetId egmParryId;
        EGMSetupUC ROB_1, egmParryId, PARRY_EXT_CONFIG, PARRY_UC_DEVICE \Joint \CommTimeout:=EGM_COMM_TIMEOUT_S;
        ! 3. one session after the other
        WHILE parryRun DO
            IF NOT AtHome() THEN
                ! Only after a communication timeout mid-throw: the arm stopped somewhere.
                ! No automatic move: the way back is not collision-checked. The operator
                ! checks the cell, then presses Start to move home slowly.
                TPWrite "parry: robot is not at home; check the cell, then press Start to move home";
                Stop;
                MoveAbsJ jtParryHome, v100, fine, tParryShield;
            ENDIF
            RunSession;
        ENDWHILE
        ! 4. clean stop
        EGMReset egmParryId;
        MoveAbsJ jtParryHome, v200, fine, tParryShield;
        TPWrite "parry: EGM stopped; sessions run:" \Num:=parrySessions;
        Stop;
    ENDPROC

    ! One EGM joint session: activate, run until convergence held for CondTime.
    PROC RunSession()
        EGMActJoint egmParryId
            \J1:=egmParryBand \J2:=egmParryBand \J3:=egmParryBand
            \J4:=egmParryBand \J5:=egmParryBand \J6:=egmParryBand
            \LpFilter:=EGM_LP_FILTER_HZ
            \SampleRate:=EGM_SAMPLE_RATE_MS
            \MaxPosDeviation:=EGM_MAX_POS_DEV_DEG
            \MaxSpeedDeviation:=EGM_MAX_SPEED_DEV_DEGS;
        ! EGM_STOP_HOLD: stay where the stream ended (home, in normal operation). Not
        ! EGM_STOP_RAMP_DOWN, which would drive back to the start position along a path
        ! nobody collision-checked. No \NoWaitCond: the call is synchronous, so a
        ! communication timeout is a recoverable error handled below.
        EGMRunJoint egmParryId, EGM_STOP_HOLD
            \J1 \J2 \J3 \J4 \J5 \J6
            \CondTime:=EGM_COND_TIME_S
            \RampInTime:=EGM_RAMP_IN_S
            \PosCorrGain:=EGM_POS_CORR_GAIN;
        parrySessions := parrySessions + 1;
    ERROR
        IF ERRNO = ERR_UDPUC_COMM THEN
            ! No EgmSensor from parryd within CommTimeout (event log 41822 "No data from
            ! the UdpUc device"): the reference is held. Count it and go on; main() checks
            ! where the arm is before the next session.
            parryCommErrors := parryCommErrors + 1;
            TPWrite "parry: no data from parryd (ERR_UDPUC_COMM), count:" \Num:=parryCommErrors;
            TRYNEXT;
        ELSE
            ! Anything else (EGM error, supervision/collision): not ours to recover from.
            ! ABB recommends EGMReset and a fresh set-up after a collision: PP to Main.
            RAISE;
        ENDIF
    ENDPROC

    ! TRUE if every joint is within HOME_TOL_DEG of jtParryHome.
    FUNC bool AtHome()
        VAR jointtarget jNow;
        jNow := CJointT();
        RETURN Abs(jNow.robax.rax_1 - jtParryHome.robax.rax_1) <= HOME_TOL_DEG
            AND Abs(jNow.robax.rax_2 - jtParryHome.robax.rax_2) <= HOME_TOL_DEG
            AND Abs(jNow.robax.rax_3 - jtParryHome.robax.rax_3) <= HOME_TOL_DEG
            AND Abs(jNow.robax.rax_4 - jtParryHome.robax.rax_4) <= HOME_TOL_DEG
            AND Abs(jNow.robax.rax_5 - jtParryHome.robax.rax_5) <= HOME_TOL_DEG
            AND Abs(jNow.robax.rax_6 - jtParryHome.robax.rax_6) <= HOME_TOL_DEG;
    ENDFUNC
ENDMODULE
