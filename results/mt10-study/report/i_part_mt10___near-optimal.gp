set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/mt10-study/report/i_part_mt10___near-optimal.png"
set title "mean b I over active entries (importance part of H), mt10 / near-optimal"
set xlabel "step"
set ylabel "mean b I"
set key outside right
set grid
set logscale y
plot "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 5 notitle, "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 5 title "harmodt-m", "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 6 notitle, "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 1 using 1:2 with lines lw 2 lt 6 title "harmodt-m [score=reference]", "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 7 notitle, "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 2 using 1:2 with lines lw 2 lt 7 title "harmodt-f", "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 3 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 8 notitle, "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 3 using 1:2 with lines lw 2 lt 8 title "harmodt-f [score=normalized]", "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 4 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 9 notitle, "results/mt10-study/report/i_part_mt10___near-optimal.dat" index 4 using 1:2 with lines lw 2 lt 9 title "harmodt-f [score=reference]"
