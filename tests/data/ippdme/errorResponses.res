00010 ! Error(0, 0000, "cause", "Buffer full")
\\
00020 ! Error(2, 0001, "cause", "Illegal tag")
\\
00030 ! Error(2, 0002, "cause", "No space at pos. 6")
\\
00040 ! Error(2, 0003, "cause", "Reserved")
\\
00050 ! Error(2, 0004, "cause", "Reserved")
\\
00060 ! Error(2, 0005, "cause", "Reserved")
\\
00070 ! Error(2, 0006, "cause", "Transaction aborted (Use ClearAllErrors to Continue)")
\\
00080 ! Error(3, 0007, "cause", "Illegal character")
\\
00090 ! Error(3, 0008, "cause", "Protocol error")
\\
00100 ! Error(3, 0500, "cause", "Emergency stop")
\\
00110 ! Error(3, 0501, "cause", "Unsupported command")
\\
00120 ! Error(3, 0502, "cause", "Incorrect arguments")
\\
00130 ! Error(9, 0503, "cause", "Controller communications failure")
\\
00140 ! Error(1, 0504, "cause", "Argument out of range")
\\
00150 ! Error(3, 0505, "cause", "Argument not recognized")
\\
00160 ! Error(3, 0506, "cause", "Argument not supported")
\\
00170 ! Error(3, 0507, "cause", "Illegal command")
\\
00180 ! Error(3, 0508, "cause", "Bad context")
\\
00190 ! Error(3, 0509, "cause", "Bad argument")
\\
00200 ! Error(3, 0510, "cause", "Bad property")
\\
00210 ! Error(3, 0511, "cause", "Error processing method")
\\
00220 ! Error(1, 0512, "cause", "No daemons are active")
\\
00230 ! Error(2, 0513, "cause", "Daemon does not exist")
\\
00240 ! Error(2, 0514, "cause", "Use ClearAllErrors to continue")
\\
00250 ! Error(2, 0515, "cause", "Daemon already exists")
\\
00260 ! Error(3, 1000, "cause", "Machine in error state")
\\
00270 ! Error(2, 1001, "cause", "Illegal touch")
\\
00280 ! Error(9, 1002, "cause", "Axis does not exist")
\\
00290 ! Error(2, 1003, "cause", "No touch")
\\
00300 ! Error(9, 1004, "cause", "Number of angles not supported on current device")
\\
00310 ! Error(3, 1005, "cause", "Error during home")
\\
00320 ! Error(2, 1006, "cause", "Surface not found")
\\
00330 ! Error(3, 1007, "cause", "Theta out of range")
\\
00340 ! Error(3, 1008, "cause", "Target position out of machine volume")
\\
00350 ! Error(3, 1009, "cause", "Air pressure out of range")
\\
00360 ! Error(2, 1010, "cause", "Vector has no norm")
\\
00370 ! Error(3, 1500, "cause", "Failed to re-seat head")
\\
00380 ! Error(3, 1501, "cause", "Probe not armed")
\\
00390 ! Error(3, 1502, "cause", "Tool not found")
\\
00400 ! Error(3, 1503, "cause", "Tool not defined")
\\
00410 ! Error(3, 2000, "cause", "Tool not calibrated")
\\
00420 ! Error(2, 2001, "cause", "Head error excessive force")
\\
00430 ! Error(3, 2002, "cause", "Type of probe does not allow this operation")
\\
00440 ! Error(3, 2500, "cause", "Machine limit encountered [Move Out Of Limits]")
\\
00450 ! Error(3, 2501, "cause", "Axis not active")
\\
00460 ! Error(3, 2502, "cause", "Axis position error")
\\
00470 ! Error(9, 2503, "cause", "Scale read head failure")
\\
00480 ! Error(3, 2504, "cause", "Collision")
\\
00490 ! Error(2, 2505, "cause", "Specified angle out of range")
\\
00500 ! Error(2, 2506, "cause", "Part not aligned")
\\
:
:
