set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "results/mt50-study/report-sub/i_part_mt50_sub-optimal.png"
set title "mean b I over active entries (importance part of H), mt50 / sub-optimal"
set xlabel "step"
set ylabel "mean b I"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
set logscale y
plot "results/mt50-study/report-sub/i_part_mt50_sub-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#D55E00" notitle, "results/mt50-study/report-sub/i_part_mt50_sub-optimal.dat" index 0 using 1:2 with lines lw 2 lc rgb "#D55E00" title "harmodt-m"
