set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "results/mt50-study/report-sub/harmony_mt50_sub-optimal_by_masks_score.png"
set title "averaged harmony score, mt50 / sub-optimal, by masks.score"
set xlabel "step"
set ylabel "harmony score"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
plot "results/mt50-study/report-sub/harmony_mt50_sub-optimal_by_masks_score.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#E69F00" notitle, "results/mt50-study/report-sub/harmony_mt50_sub-optimal_by_masks_score.dat" index 0 using 1:2 with lines lw 2 lc rgb "#E69F00" title "harmodt-f [score=normalized] (with masks)"
