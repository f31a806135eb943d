set encoding utf8
set terminal pngcairo size 1500,1900 font ',11'
set output 'scale.png'
set multiplot layout 4,2
set key top right font ',9'
set grid
set datafile missing 'nan'
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'A_l'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:3:4 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):3:5:6 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.29 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] 0.3070114143 + 9.756518685 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 0.355794 0.0212827
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'B_l'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:7:8 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):7:9:10 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', -0.22 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] -0.1682957685 + -11.62633271 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 -0.226427 0.0283403
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'A_s'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:11:12 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):11:13:14 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.07 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] -0.03001396791 + 3.319933623 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 -0.0134143 0.0299849
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'B_s'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:15:16 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):15:17:18 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.22 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] 0.4825048851 + 1.333774052 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 0.489174 0.0374286
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'c_{s,peak}'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:19:20 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):19:21:22 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.376 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] 0.4008778438 + -1.603379811 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 0.392861 0.00543339
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'Φ_{max}/(d_s γ̇)'
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:23:24 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):23:25:26 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', [0.005:0.04] 0.05714958623 + 1.268195967 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 0.0634906 0.00263824
e
set xlabel '1/W (1/d_l), top axis W'
set ylabel 'S''
set xrange [0:0.045]
set x2range [0:0.045]
set x2tics ('200' 0.005, '100' 0.01, '75' 0.01333, '50' 0.02, '40' 0.025, '25' 0.04)
plot 'scale.dat' u 2:27:28 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u ($2*1.02):27:29:30 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.204999 w l dt 2 lc 'red' t 'paper (W = 200 d_l)', [0.005:0.04] 0.2304243084 + 2.983449685 * x w l lc 'dark-green' t 'weighted fit in 1/W', '-' u 1:2:3 w yerrorbars pt 5 ps 1.3 lc 'dark-green' t 'extrapolated to W = 200 d_l'
0.005 0.245342 0.00510426
e
unset multiplot
set output
unset x2tics
set terminal pngcairo size 1500,900 font ',11'
set output 'scale_vs_W.png'
set multiplot layout 2,3
set xrange [20:210]
set xlabel 'W / d_l'
set ylabel 'A_l'
plot 'scale.dat' u 1:3:4 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u 1:3:5:6 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.29 w l dt 2 lc 'red' t 'paper'
set ylabel 'B_l'
plot 'scale.dat' u 1:7:8 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u 1:7:9:10 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', -0.22 w l dt 2 lc 'red' t 'paper'
set ylabel 'c_{s,peak}'
plot 'scale.dat' u 1:19:20 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u 1:19:21:22 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.376 w l dt 2 lc 'red' t 'paper'
set ylabel 'S''
plot 'scale.dat' u 1:27:28 w yerrorbars pt 7 lc 'black' t 'segflux ± se', '' u 1:27:29:30 w yerrorbars pt 6 lc 'blue' t '90 % bootstrap', 0.204999 w l dt 2 lc 'red' t 'paper'
set ylabel 'mean |Δc_{dep}|'
plot 'scale.dat' u 1:34 w lp t 'linear, exp', 'scale.dat' u 1:35 w lp t 'quadratic, exp', 'scale.dat' u 1:36 w lp t 'savage-lun, exp', 'scale.dat' u 1:37 w lp t 'linear, mea', 'scale.dat' u 1:38 w lp t 'quadratic, mea', 'scale.dat' u 1:39 w lp t 'savage-lun, mea'
set ylabel 'α (deg), δ/d̄'
plot 'scale.dat' u 1:31 w lp t 'alpha (deg)', '' u 1:33 w lp t 'delta/dbar'
unset multiplot
