set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.png"
set title "evaluation during training, mt50 / sub-optimal"
set xlabel "step"
set ylabel "success (suite mean)"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
set autoscale xfixmax
set offsets graph 0, graph 0.03, graph 0, graph 0
plot "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#009E73" notitle, "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 0 using 1:2 with lines lw 2 lc rgb "#009E73" title "prompt-dt (3 seeds)", "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 1 using 1:2 with points pt 7 ps 1.5 lc rgb "#009E73" notitle, "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#000000" notitle, "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 2 using 1:2 with lines lw 2 lc rgb "#000000" title "mtiql (3 seeds)", "/work/main/results/mt50-mtiql/report-sub/eval_mt50_sub-optimal.dat" index 3 using 1:2 with points pt 7 ps 1.5 lc rgb "#000000" notitle, NaN with points pt 7 ps 1.5 lc rgb "#555555" title "final evaluation (last checkpoint)"
