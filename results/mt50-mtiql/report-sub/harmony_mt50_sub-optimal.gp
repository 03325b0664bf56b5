set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt50-mtiql/report-sub/harmony_mt50_sub-optimal.png"
set title "averaged harmony score, mt50 / sub-optimal"
set xlabel "step"
set ylabel "harmony score"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
plot "/work/main/results/mt50-mtiql/report-sub/harmony_mt50_sub-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#009E73" notitle, "/work/main/results/mt50-mtiql/report-sub/harmony_mt50_sub-optimal.dat" index 0 using 1:2 with lines lw 2 lc rgb "#009E73" title "prompt-dt (without masks)"
