00001 StartSession()
\\
00002 Home()
\\
00003 ChangeTool("NoTool")
\\
00010 SetProp(Tool.GoToPar.Speed(0))
\\
00020 SetProp(Tool.GoToPar.Speed(123))
\\
00030 SetProp(Tool.GoToPar.Speed(+90))
\\
00040 SetProp(Tool.GoToPar.Speed(-90))
\\
00050 SetProp(Tool.GoToPar.Speed(12.2))
\\
00060 SetProp(Tool.GoToPar.Speed(+1.2))
\\
00070 SetProp(Tool.GoToPar.Speed(-1.2))
\\
00080 SetProp(Tool.GoToPar.Speed(1234567890123456))
\\
00090 SetProp(Tool.GoToPar.Speed(1.234567890123456))
\\
00100 SetProp(Tool.GoToPar.Speed(+1.234567890123456))
\\
00110 SetProp(Tool.GoToPar.Speed(-0000))
\\
00120 SetProp(Tool.GoToPar.Speed(0090))
\\
00130 SetProp(Tool.GoToPar.Speed(+0090))
\\
00140 SetProp(Tool.GoToPar.Speed(-0090))
\\
00150 SetProp(Tool.GoToPar.Speed(+0000.5))
\\
00160 SetProp(Tool.GoToPar.Speed(+0000.5E7))
\\
00170 SetProp(Tool.GoToPar.Speed(3.9E2))
\\
00180 SetProp(Tool.GoToPar.Speed(1.3E02))
\\
00190 SetProp(Tool.GoToPar.Speed(3.8E002))
\\
00200 SetProp(Tool.GoToPar.Speed(+6.333E1))
\\
00210 SetProp(Tool.GoToPar.Speed(-9.333E01))
\\
00220 SetProp(Tool.GoToPar.Speed(+1.234567890123456E003))
\\
00230 SetProp(Tool.GoToPar.Speed(+1.234567890123456E-123))
\\
00240 SetProp(Tool.GoToPar.Speed(+6.333E+01))
\\
00250 SetProp(Tool.GoToPar.Speed(+6.382E-01))
\\
00260 SetProp(Tool.GoToPar.Speed(-6.333E+01))
\\
00270 SetProp(Tool.GoToPar.Speed(-6.382E-012))
\\
00280 SetProp(Tool.GoToPar.Speed(3.9e2))
\\
00290 SetProp(Tool.GoToPar.Speed(1.3e02))
\\
00300 SetProp(Tool.GoToPar.Speed(3.8e002))
\\
00310 SetProp(Tool.GoToPar.Speed(+6.333e1))
\\
00320 SetProp(Tool.GoToPar.Speed(-9.333e01))
\\
00330 SetProp(Tool.GoToPar.Speed(+1.234567890123456e003))
\\
00340 SetProp(Tool.GoToPar.Speed(+1.234567890123456e-123))
\\
00350 SetProp(Tool.GoToPar.Speed(+6.333e+01))
\\
00360 SetProp(Tool.GoToPar.Speed(+6.382e-01))
\\
00370 SetProp(Tool.GoToPar.Speed(-6.333e+01))
\\
00380 SetProp(Tool.GoToPar.Speed(-6.382e-012))
\\
00390 SetProp(Tool.GoToPar.Speed(.123))
\\
00400 SetProp(Tool.GoToPar.Speed(123.))
\\
09999 EndSession()
\\
:
:
